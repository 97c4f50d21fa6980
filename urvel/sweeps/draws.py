"""Monte-Carlo axes: configurations drawn at random, reproducibly, within the joint limits.

A ``sweep:`` section may mix list axes (the grid) with random axes, drawn ``samples`` times::

    sweep:
      samples: 500                       # 1 … 100 000
      seed: 1                            # 0 … 2⁶⁴ − 1; default 0
      simulation.initial: uniform        # anywhere within the joint limits
      targets.goal: {uniform: {around: singular_1, radius: 0.2}}   # within ±0.2 rad of a configuration
      controller.lambda: [0.0, 0.01, 0.05]

runs every sample with every grid point (500 × 3 variants, ``sample=0017,lambda=0.01``). ``around``
may list several configurations, ``{around: [singular_1, singular_2], radius: 0.2}``: they are then a
grid axis of their own (``sample=0017,around=singular_1,lambda=0.01``), drawn from the same u. Only
configurations can be drawn: ``simulation.initial``, and ``targets.NAME`` (the target becomes the pose
of the drawn configuration, ``{joints: q}``).

The draws, in the parent and nowhere else: ``u = Generator(PCG64(seed)).random((samples, A, n))``, for
the A random axes in the section's order and the robot's n joints, so sample k reads the same numbers
whatever the number of samples, machines or workers. Each grid point maps them onto its own box,
q_j = lo_j + u_j·(hi_j − lo_j): the joint limits [lower_j, upper_j] for ``uniform``, and
[c_j − r, c_j + r] ∩ [lower_j, upper_j] for ``around: c`` (a singular entry, a joints target or a list of
angles, read before any draw) with ``radius: r`` [rad]. A joint without limits is drawn in [−π, π]; one
with a single limit, over one turn from it. Every sample thus sees the same numbers u under every λ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from urvel.scenario import ScenarioError
from urvel.sweeps.axes import SAMPLE, Axis, is_number, make_axis

if TYPE_CHECKING:
    from urvel.plan import Plan

MAX_SAMPLES = 100_000
MAX_SEED = 2**64 - 1
UNIFORM = "uniform"
DRAWABLE = "simulation.initial or targets.NAME"


@dataclass(frozen=True)
class Draw:
    """One random axis: the path it sets and, for a draw near a configuration, its centre and radius."""

    path: str  # "simulation.initial" or "targets.NAME"
    key: str  # its key in the sweep: section, for error messages
    around: str | list[float] | tuple[str, ...] | None = None  # a tuple: several centres, a grid axis
    radius_rad: float | None = None


@dataclass(frozen=True)
class Draws:
    """The random axes of a sweep and their numbers u ∈ [0, 1), shape (samples, axes, joints)."""

    seed: int
    draws: tuple[Draw, ...]
    unit: np.ndarray

    @property
    def samples(self) -> int:
        return int(self.unit.shape[0])

    def axis(self) -> Axis:
        """The ``sample`` axis: its labels are zero-padded sample numbers (``0017``), at least 4 digits."""
        width = max(4, len(str(self.samples - 1)))
        return Axis(
            SAMPLE, SAMPLE, tuple(range(self.samples)), tuple(f"{k:0{width}d}" for k in range(self.samples))
        )

    def centre_axes(self, file: str) -> list[Axis]:
        """A grid axis for each random axis drawn around several configurations."""
        out = []
        for d in self.draws:
            if isinstance(d.around, tuple):
                axis = make_axis(f"{d.path}.around", list(d.around), file, f"{d.key}.uniform.around", False)
                out.append(replace(axis, centre_of=d.path))
        return out

    def apply(self, data: dict, k: int, point: Plan, file: str, centres: dict[str, str]) -> None:
        """Set sample ``k`` of every random axis inside ``data``, mapped onto the limits of ``point``
        (the plan of this grid point before the draws); ``centres``: the centre each centre axis picked."""
        for a, d in enumerate(self.draws):
            lo, hi = box(replace(d, around=centres.get(d.path, d.around)), point, file)
            if len(lo) != self.unit.shape[2]:
                raise ScenarioError(file, d.key, "every grid point must have the same number of joints")
            q = np.minimum(lo + self.unit[k, a] * (hi - lo), hi)
            values = [float(x) for x in q]
            if d.path == "simulation.initial":
                data.setdefault("simulation", {})["initial"] = values
            else:
                data["targets"][d.path.split(".", 1)[1]] = {"joints": values}


def box(d: Draw, point: Plan, file: str) -> tuple[np.ndarray, np.ndarray]:
    """[lo, hi] per joint [rad] for draw ``d`` at this grid point (see the module's docstring)."""
    lower, upper = point.q_lower, point.q_upper
    lo = np.where(np.isfinite(lower), lower, np.where(np.isfinite(upper), upper - 2 * math.pi, -math.pi))
    hi = np.where(np.isfinite(upper), upper, np.where(np.isfinite(lower), lower + 2 * math.pi, math.pi))
    if d.around is None:
        return lo, hi
    key = f"{d.key}.uniform.around"
    assert not isinstance(d.around, tuple)  # a centre axis picks one
    if isinstance(d.around, str):
        if d.around not in point.goal_names or point.goal_joints[point.goal_names.index(d.around)] is None:
            known = [n for n, q in zip(point.goal_names, point.goal_joints, strict=True) if q is not None]
            raise ScenarioError(
                file, key, f"unknown configuration {d.around!r} (known: {', '.join(known) or 'none'})"
            )
        centre = point.goal_joints[point.goal_names.index(d.around)]
    else:
        centre = np.asarray(d.around, dtype=float)
    if centre is None or len(centre) != point.nv:
        raise ScenarioError(file, key, f"expected {point.nv} joint angles, got {len(d.around)}")
    r = float(d.radius_rad or 0.0)
    lo, hi = np.maximum(centre - r, lower), np.minimum(centre + r, upper)
    if np.any(lo > hi):
        raise ScenarioError(file, key, "the box around it lies outside the joint limits")
    return lo, hi


def _whole(value: Any, low: int, high: int, file: str, key: str) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or not low <= value <= high:
        raise ScenarioError(file, key, f"expected a whole number from {low} to {high}, got {value!r}")
    return value


def is_random(value: Any) -> bool:
    """``uniform`` or ``{uniform: …}``: a random axis, not a list of values."""
    return value == UNIFORM or (isinstance(value, dict) and UNIFORM in value)


def _draw(key: str, value: Any, targets: dict, file: str) -> Draw:
    where = f"sweep.{key}"
    is_target = key.startswith("targets.") and key.count(".") == 1
    if key != "simulation.initial" and not is_target:
        raise ScenarioError(file, where, f"only {DRAWABLE} can be drawn at random (uniform)")
    if is_target and key.split(".", 1)[1] not in targets:
        known = ", ".join(targets) or "none"
        raise ScenarioError(file, where, f"no target {key.split('.', 1)[1]!r} to draw (known: {known})")
    if value == UNIFORM:
        return Draw(key, where)
    if set(value) != {UNIFORM} or not isinstance(value[UNIFORM], dict):
        raise ScenarioError(file, where, "expected uniform or {uniform: {around: NAME, radius: R}}")
    spec = value[UNIFORM]
    extra = set(spec) - {"around", "radius"}
    if extra or "around" not in spec or "radius" not in spec:
        bad = sorted(extra)[0] if extra else ("around" if "around" not in spec else "radius")
        what = "unknown key" if extra else "missing: give both around and radius"
        raise ScenarioError(file, f"{where}.uniform.{bad}", what)
    around, radius = spec["around"], spec["radius"]
    if isinstance(around, list) and around and all(isinstance(v, str) for v in around):
        around = tuple(around)  # several centres
    ok_list = isinstance(around, list) and around and all(is_number(v) for v in around)
    if not (isinstance(around, str | tuple) or ok_list):
        raise ScenarioError(
            file,
            f"{where}.uniform.around",
            f"expected a configuration's name or joint angles, got {around!r}",
        )
    if not is_number(radius) or not 0 < radius <= 2 * math.pi:
        raise ScenarioError(
            file, f"{where}.uniform.radius", f"expected a radius in (0, 2π] rad, got {radius!r}"
        )
    centre = around if isinstance(around, str | tuple) else [float(v) for v in around]
    return Draw(key, where, centre, float(radius))


def split_section(section: dict, targets: dict, nv: int, file: str) -> tuple[dict, Draws | None]:
    """The sweep: section's list axes, and its random axes drawn (None when it has none)."""
    grid = {k: v for k, v in section.items() if k not in ("samples", "seed") and not is_random(v)}
    draws = [_draw(k, v, targets, file) for k, v in section.items() if is_random(v)]
    if not draws:
        for key in ("samples", "seed"):
            if key in section:
                raise ScenarioError(file, f"sweep.{key}", "no axis to draw: give one as uniform")
        return grid, None
    if "samples" not in section:
        raise ScenarioError(file, draws[0].key, "a random axis needs sweep.samples (how many draws)")
    samples = _whole(section["samples"], 1, MAX_SAMPLES, file, "sweep.samples")
    seed = _whole(section.get("seed", 0), 0, MAX_SEED, file, "sweep.seed")
    rng = np.random.Generator(np.random.PCG64(seed))
    return grid, Draws(seed, tuple(draws), rng.random((samples, len(draws), nv)))
