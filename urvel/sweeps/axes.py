"""Sweep axes: a named list of values, how each value reads in a folder name, and how it is applied.

An axis sets ``lambda`` (controller.lambda), ``weights`` (``a:b`` sets K_position = a·I and
K_orientation = b·I), or any dotted path of the scenario. Its values keep the order they were given in.

Folder names (``lambda=0.05,velocity_limit=clip``) name every axis the same way, by its *key*: the last
part of its path (``velocity_limit``, ``model``, ``initial``), or as many trailing parts as it takes to
tell two axes of one sweep apart (``weights.position.0``) and never a bare list index. The CSV columns
and report.md use the same keys; ``sample`` is the key of the Monte-Carlo draws (urvel.sweeps.draws).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import yaml

from urvel.scenario import ScenarioError, parse_value, set_path
from urvel.scenario.badinput import nonfinite

ALIASES = {"controller.lambda": "lambda", "lambda": "lambda", "weights": "weights"}
SAMPLE = "sample"  # the key of the Monte-Carlo sample number
_BAD_LABEL_CHARS = set("/\\,=\n\t ")


@dataclass(frozen=True)
class Axis:
    """One swept setting: ``path`` is what it sets; ``name`` its key in folder names and CSV columns;
    ``labels[i]`` names ``values[i]``."""

    name: str  # "lambda", "weights", "velocity_limit", "sample" …
    path: str  # "lambda", "weights", a dotted path, or "sample"
    values: tuple[Any, ...]
    labels: tuple[str, ...]
    centre_of: str | None = None  # set: it picks the centre of this random axis, and sets nothing itself

    def apply(self, data: dict, value: Any) -> None:
        """Set this axis to ``value`` inside a raw scenario mapping."""
        if self.centre_of is not None:
            return
        if self.path == "weights":
            a, b = value
            set_path(data, "controller.weights.position", [a, a, a])
            set_path(data, "controller.weights.orientation", [b, b, b])
        elif self.path == "lambda":
            set_path(data, "controller.lambda", value)
        else:
            set_path(data, self.path, value)


def with_keys(axes: list[Axis]) -> list[Axis]:
    """The axes with their folder keys: the shortest trailing part of each path that is unique here."""
    parts = [a.path.split(".") for a in axes]
    keys = []
    for p in parts:
        n = 2 if len(p) > 1 and p[-1].isdigit() else 1  # "position.0", not "0"
        while n < len(p) and sum(q[-n:] == p[-n:] for q in parts) > 1:
            n += 1
        keys.append(".".join(p[-n:]))
    return [replace(a, name=k) for a, k in zip(axes, keys, strict=True)]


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


def is_number(value: Any) -> bool:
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
    elif isinstance(item, list | tuple) and len(item) == 2 and all(is_number(v) for v in item):
        a, b = float(item[0]), float(item[1])
    else:
        hint = " (quote it: YAML reads an unquoted 1:30 as a base-60 number)" if is_number(item) else ""
        raise ScenarioError(file, key, f"expected {form}, got {item!r}{hint}")
    if not (np.isfinite(a) and np.isfinite(b)) or a < 0 or b < 0 or a == b == 0:
        raise ScenarioError(file, key, f"weights must be finite, ≥ 0 and not both zero, got {item!r}")
    return a, b


def make_axis(name: str, raw_values: list[Any], file: str, key: str, from_text: bool) -> Axis:
    """Check and label an axis's values, in the order given. ``from_text``: ``--values`` strings.

    Its folder key is the path until ``with_keys`` shortens it."""
    path = ALIASES.get(name, name)
    if not raw_values:
        raise ScenarioError(file, key, "no values to sweep")
    if path == "weights":
        values: list[Any] = [parse_weights(v, file, key) for v in raw_values]
        labels = [f"{value_label(a)}:{value_label(b)}" for a, b in values]
    else:
        if path.split(".")[0] == "sweep":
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
            if path == "lambda" and not is_number(item):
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
    return Axis(path, path, tuple(values), tuple(labels))
