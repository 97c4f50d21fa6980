"""Sweeps: expand axes into fully validated variant scenarios, then run them batched.

An axis is a named list of values applied to the raw scenario mapping: ``lambda`` (controller.lambda),
``weights`` (``a:b`` sets K_position = a·I and K_orientation = b·I), or any dotted path. Every variant is
rebuilt from a deep copy of that mapping and validated like a scenario file, so a bad value is reported
as ``error: <file>: <key>: <what>`` before anything runs.

Variants that share a robot and a step count step together as one batch (urvel.simulate); with
``jobs > 1`` the batches run on Dask workers (urvel.sweeps.batches). Either way a variant gives the same
bits as the same scenario run alone. urvel.sweeps.run runs a sweep into its folder.
"""

from __future__ import annotations

import copy
import itertools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from urvel.plan import Plan, build_plan
from urvel.scenario import ScenarioError, apply_overrides, parse_value, read_yaml, set_path, validate
from urvel.scenario.badinput import nonfinite
from urvel.sweeps.run import run_sweep

__all__ = ["Axis", "Sweep", "Variant", "expand", "make_axis", "plan_sweep", "run_sweep"]

DEFAULT_LAMBDAS = (0.0, 0.01, 0.05, 0.1, 0.2)
DEFAULT_WEIGHTS = ("1:0.1", "1:0.5", "1:1", "1:2")
ALIASES = {"controller.lambda": "lambda", "lambda": "lambda", "weights": "weights"}
_BAD_LABEL_CHARS = set("/\\,=\n\t ")


@dataclass(frozen=True)
class Axis:
    """One swept setting: ``name`` labels folders and CSV columns; ``labels[i]`` names ``values[i]``."""

    name: str  # "lambda", "weights" or a dotted path
    values: tuple[Any, ...]
    labels: tuple[str, ...]

    def apply(self, data: dict, value: Any) -> None:
        """Set this axis to ``value`` inside a raw scenario mapping."""
        if self.name == "weights":
            a, b = value
            set_path(data, "controller.weights.position", [a, a, a])
            set_path(data, "controller.weights.orientation", [b, b, b])
        elif self.name == "lambda":
            set_path(data, "controller.lambda", value)
        else:
            set_path(data, self.name, value)


@dataclass(frozen=True)
class Variant:
    """One point of the sweep: its folder name, its axis labels, its raw mapping and its plan."""

    label: str  # e.g. "lambda=0.05" or "lambda=0.05,weights=1:0.5"
    values: dict[str, str]  # axis name -> value label
    data: dict  # the raw scenario mapping, validated
    plan: Plan


@dataclass(frozen=True)
class Sweep:
    file: str
    base_dir: Path
    kind: str  # "lambda", "weights", "grid" or the swept path: names the default output folder
    axes: tuple[Axis, ...]
    variants: tuple[Variant, ...]

    @property
    def name(self) -> str:
        return self.variants[0].plan.scenario.name

    @property
    def default_out(self) -> Path:
        return Path("recordings") / f"{self.name}-sweep-{self.kind}"

    @property
    def run_steps(self) -> int:
        return sum(v.plan.n_steps for v in self.variants)


# --- values and labels --------------------------------------------------------------------------------


def value_label(value: Any) -> str:
    """The shortest text that names a value in a folder name: 0.05, 0, 1e-05, ur5, adaptive-0.1-0.05."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return str(int(value)) if value.is_integer() and abs(value) < 1e15 else repr(value)
    if isinstance(value, dict):
        return "-".join(_flatten_label(value))
    return str(value)


def _flatten_label(value: Any) -> list[str]:
    """{adaptive: {lambda_max: 0.1, sigma_threshold: 0.05}} → adaptive, 0.1, 0.05: the form, then its numbers."""
    if isinstance(value, dict):
        return [part for k, v in value.items() for part in (str(k), *_leaves(v))]
    return [value_label(value)]


def _leaves(value: Any) -> list[str]:
    if isinstance(value, dict):
        return [part for v in value.values() for part in _leaves(v)]
    return [value_label(value)]


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def split_values(text: str) -> list[str]:
    """``--values`` items: comma-separated, blanks ignored."""
    return [item.strip() for item in text.split(",") if item.strip()]


def parse_weights(item: Any, file: str, key: str) -> tuple[float, float]:
    """``a:b`` (or ``[a, b]`` in a sweep: section) → (a, b), both finite and ≥ 0, not both zero."""
    form = "position:orientation weights such as 1:0.5"
    if isinstance(item, str):
        parts = item.split(":")
        try:
            if len(parts) != 2:
                raise ValueError
            a, b = float(parts[0]), float(parts[1])
        except ValueError:
            raise ScenarioError(file, key, f"expected {form}, got {item!r}") from None
    elif isinstance(item, list | tuple) and len(item) == 2 and all(_is_number(v) for v in item):
        a, b = float(item[0]), float(item[1])
    else:
        hint = " (quote it: YAML reads an unquoted 1:30 as a base-60 number)" if _is_number(item) else ""
        raise ScenarioError(file, key, f"expected {form}, got {item!r}{hint}")
    if not (np.isfinite(a) and np.isfinite(b)) or a < 0 or b < 0 or a == b == 0:
        raise ScenarioError(file, key, f"weights must be finite, ≥ 0 and not both zero, got {item!r}")
    return a, b


def make_axis(name: str, raw_values: list[Any], file: str, key: str, from_text: bool) -> Axis:
    """Check and label an axis's values. ``from_text``: the values are ``--values`` strings."""
    name = ALIASES.get(name, name)
    if not raw_values:
        raise ScenarioError(file, key, "no values to sweep")
    if name == "weights":
        values: list[Any] = [parse_weights(v, file, key) for v in raw_values]
        labels = [f"{value_label(a)}:{value_label(b)}" for a, b in values]
    else:
        if name.split(".")[0] == "sweep":
            raise ScenarioError(file, key, "the sweep: section itself cannot be swept")
        values = []
        for item in raw_values:
            if from_text:
                try:
                    item = parse_value(item)
                except yaml.YAMLError:
                    raise ScenarioError(file, key, f"cannot read value {item!r}") from None
            if nonfinite(item) is not None:
                raise ScenarioError(file, key, f"sweep values must be finite, got {item!r}")
            if name == "lambda" and not _is_number(item):
                raise ScenarioError(file, key, f"expected numbers for lambda, got {item!r}")
            if isinstance(item, list) or item is None:
                raise ScenarioError(file, key, f"sweep values must be scalars or names, got {item!r}")
            values.append(item)
        labels = [value_label(v) for v in values]
    for label in labels:
        if _BAD_LABEL_CHARS & set(label) or label.startswith("."):
            raise ScenarioError(file, key, f"value {label!r} cannot name a folder (no / , = or spaces)")
    seen = [x for i, x in enumerate(labels) if x in labels[:i]]
    if seen:
        raise ScenarioError(file, key, f"value {seen[0]} is given twice")
    return Axis(name, tuple(values), tuple(labels))


def _section_values(section: dict, name: str) -> tuple[str, list[Any]] | None:
    for key, values in section.items():
        if ALIASES.get(key, key) == ALIASES.get(name, name):
            return key, values
    return None


# --- expanding -----------------------------------------------------------------------------------------


def plan_sweep(
    kind: str,
    scenario: Path,
    values: str | None = None,
    overrides: list[str] | None = None,
) -> Sweep:
    """Read a scenario, build the axes of ``kind`` and every variant; raise ScenarioError on bad input.

    kind: ``lambda``, ``weights``, ``grid`` or a dotted path. Values come from ``values`` (the
    ``--values`` text), else from the scenario's ``sweep:`` section, else (λ and weights) a built-in list.
    """
    file = str(scenario)
    data = read_yaml(scenario)
    if not isinstance(data, dict):
        raise ScenarioError(file, "", "a scenario must be a YAML mapping")
    data = apply_overrides(data, list(overrides or []), file)
    base = validate(data, file)  # the scenario itself must be valid before its variants are
    section = base.sweep
    axes: list[Axis]
    if kind == "grid":
        if values is not None:
            raise ScenarioError(file, "--values", "grid takes its axes from the scenario's sweep: section")
        if not section:
            raise ScenarioError(file, "sweep", "no axes to sweep: add a sweep: section (path: [values])")
        axes = [make_axis(k, list(v), file, f"sweep.{k}", from_text=False) for k, v in section.items()]
        names = [a.name for a in axes]
        if len(set(names)) != len(names):
            raise ScenarioError(file, "sweep", f"an axis is given twice: {names}")
    elif values is not None:
        axes = [make_axis(kind, split_values(values), file, "--values", from_text=True)]
    elif (found := _section_values(section, kind)) is not None:
        axes = [make_axis(kind, list(found[1]), file, f"sweep.{found[0]}", from_text=False)]
    elif ALIASES.get(kind) == "lambda":
        axes = [make_axis(kind, list(DEFAULT_LAMBDAS), file, "--values", from_text=False)]
    elif kind == "weights":
        axes = [make_axis(kind, list(DEFAULT_WEIGHTS), file, "--values", from_text=False)]
    else:
        raise ScenarioError(file, "--values", f"give values to sweep {kind} (or list them under sweep:)")
    kind_name = "grid" if kind == "grid" else axes[0].name
    variants = expand(data, axes, file, scenario.parent)
    return Sweep(file, scenario.parent, kind_name, tuple(axes), tuple(variants))


def expand(data: dict, axes: list[Axis], file: str, base_dir: Path) -> list[Variant]:
    """The Cartesian product of the axes, each point rebuilt from ``data`` and validated."""
    out = []
    for combo in itertools.product(*(range(len(a.values)) for a in axes)):
        variant = copy.deepcopy(data)
        variant.pop("sweep", None)  # a variant is a single run
        labels = {}
        for axis, i in zip(axes, combo, strict=True):
            try:
                axis.apply(variant, copy.deepcopy(axis.values[i]))
            except KeyError as exc:
                raise ScenarioError(file, str(exc.args[0]), "no such key to sweep") from None
            labels[axis.name] = axis.labels[i]
        label = ",".join(f"{k}={v}" for k, v in labels.items())
        try:
            scenario = validate(variant, file)
            plan = build_plan(scenario, file, base_dir)
        except ScenarioError as exc:
            raise ScenarioError(exc.file, exc.key, f"{exc.what} (sweep variant {label})") from None
        out.append(Variant(label, labels, variant, plan))
    return out
