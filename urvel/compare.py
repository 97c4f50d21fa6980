"""``urvel compare``: the built-in law and a user's (``--law``) run side by side, and where they part.

Both runs step the same plan without recording. For the command u and for q it reports the first step
where the two differ by more than ``TOL`` (max over the joints of |Δ|) and the largest difference over
the run (q_N included). Where the user's file also defines the exercise's blocks, each is evaluated on
the inputs of the user law's call at that first step (or its first call, if u never departs) and held
against the built-in piece of the same quantity (urvel.control), so that the student sees which block
is wrong:

    orientation_error(q_goal, q)                    control.orientation_error
    weighted_error(e_position, e_orientation, K_position, K_orientation)   the law's compiled weighting
    dls(J, lam) = Jᵀ(J Jᵀ + 2λ²I)⁻¹  (nv, 6)        fallback.resolve, column by column: the built-in
                                                    command for each unit error, its fallback included
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from urvel.control import orientation_error
from urvel.control.fallback import resolve
from urvel.control.law import weighted_error
from urvel.control.user import LawFailed, State, UserLaw
from urvel.errors import RunError
from urvel.plan import Plan
from urvel.simulate import run_arrays

TOL = 1e-9  # a difference at most this large is no difference [rad/s, rad, or the block's unit]
BLOCKS = ("orientation_error", "weighted_error", "dls")


@dataclass(frozen=True)
class Comparison:
    """What ``urvel compare --json`` prints; None for a quantity that never departs by more than TOL."""

    first_step: dict[str, int | None]  # "u", "q"
    max_abs_difference: dict[str, float | None]
    blocks: dict[str, float | str | None]  # a block that fails: what was wrong
    block_step: int | None  # the step whose inputs the blocks were evaluated on
    n_steps: int
    dt_s: float

    def as_json(self) -> dict:
        return {
            "first_step": self.first_step,
            "max_abs_difference": self.max_abs_difference,
            "blocks": self.blocks,
        }


class _Watch:
    """The user law, called as usual, keeping its first State and the one where u first departs."""

    def __init__(self, law, u_ref: np.ndarray, law_steps: np.ndarray):
        self.law, self.u_ref, self.law_steps = law, u_ref, law_steps
        self.calls = 0
        self.first: tuple[int, State] | None = None
        self.departed: tuple[int, State] | None = None

    def __call__(self, s: State) -> object:
        u = self.law(s)
        k = int(self.law_steps[self.calls])
        self.calls += 1
        if self.first is None:
            self.first = (k, s)
        if self.departed is None and not _max_abs(u, self.u_ref[k]) <= TOL:
            self.departed = (k, s)
        return u


def _max_abs(a: object, b: np.ndarray) -> float:
    """max |a − b|, inf where a is not an array of b's shape."""
    try:
        a = np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        return math.inf
    return float(np.max(np.abs(a - b))) if a.shape == b.shape else math.inf


def _first(diff: np.ndarray) -> int | None:
    over = np.flatnonzero(diff > TOL)
    return int(over[0]) if len(over) else None


def _largest(diff: np.ndarray) -> float | None:
    largest = float(np.max(diff)) if len(diff) else 0.0
    return largest if largest > TOL else None


def compare(plan: Plan, law: UserLaw) -> Comparison:
    """Run ``plan`` with the built-in law and with ``law``; RunError if the user law fails."""
    (ref,), ref_final = run_arrays([plan])
    module = law.module()
    watch = _Watch(law.load(module), ref.u, np.flatnonzero(~ref.reset))
    try:
        (mine,), mine_final = run_arrays([plan], law=watch)
    except LawFailed as exc:
        raise RunError(exc.line(law)) from None
    du = np.max(np.abs(mine.u - ref.u), axis=1)
    q_ref = np.vstack([ref.q, ref_final[0].q])
    dq = np.max(np.abs(np.vstack([mine.q, mine_final[0].q]) - q_ref), axis=1)
    at = watch.departed or watch.first
    blocks = {} if at is None else block_differences(module, at[1])
    return Comparison(
        first_step={"u": _first(du), "q": _first(dq)},
        max_abs_difference={"u": _largest(du), "q": _largest(dq)},
        blocks=blocks,
        block_step=None if at is None else at[0],
        n_steps=plan.n_steps,
        dt_s=plan.dt_s,
    )


def builtin_blocks(s: State) -> dict[str, tuple[tuple, np.ndarray]]:
    """Each block's inputs at State s, and urvel's own value of it there."""
    X = np.concatenate([s.position, s.quaternion[1:], s.quaternion[:1]])  # Pinocchio's x y z qx qy qz qw
    e_position = s.goal_position - s.position
    e_orientation = orientation_error(s.goal_quaternion, X)
    e = weighted_error(s.K_position, e_position, s.K_orientation, e_orientation)
    dls = np.column_stack([resolve(s.J, unit, s.lam, math.inf)[0] for unit in np.eye(6)])
    return {
        "orientation_error": ((s.goal_quaternion, s.quaternion), e_orientation),
        "weighted_error": ((e_position, e_orientation, s.K_position, s.K_orientation), e),
        "dls": ((s.J, s.lam), dls),
    }


def block_differences(module, s: State) -> dict[str, float | str | None]:
    """max |user block − built-in| for each block the module defines (None: within TOL)."""
    out: dict[str, float | str | None] = {}
    for name, (args, expected) in builtin_blocks(s).items():
        block = getattr(module, name, None)
        if not callable(block):
            continue
        try:
            got = np.asarray(block(*(np.array(a) for a in args)), dtype=float)
        except Exception as exc:
            out[name] = " ".join(f"raised {type(exc).__name__}: {exc}".split())
            continue
        if got.shape != expected.shape:
            out[name] = f"returned shape {got.shape}, expected {expected.shape}"
            continue
        if not np.all(np.isfinite(got)):
            out[name] = "returned a non-finite value"
            continue
        diff = float(np.max(np.abs(got - expected)))
        out[name] = diff if diff > TOL else None
    return out


def text(c: Comparison, law: UserLaw, name: str) -> list[str]:
    """The comparison for a person: where u and q part, and which block differs."""
    lines = [f"built-in law against {law.label}, {name} ({c.n_steps} steps of {c.dt_s:g} s)"]
    for key, unit in (("u", "rad/s"), ("q", "rad")):
        k, d = c.first_step[key], c.max_abs_difference[key]
        if k is None:
            lines.append(f"  {key} [{unit}]: the same to {TOL:g} at every step")
        else:
            lines.append(
                f"  {key} [{unit}]: first departs at step {k} (t = {k * c.dt_s:g} s); largest |Δ| {d:.3g}"
            )
    if c.blocks:
        lines.append(f"blocks, on the inputs of step {c.block_step}:")
        for block, found in c.blocks.items():
            verdict = found if isinstance(found, str) else "the same"
            if isinstance(found, float):
                verdict = f"differs: max |Δ| {found:.3g}"
            lines.append(f"  {block:<18} {verdict}")
    return lines
