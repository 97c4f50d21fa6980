"""The scenario format: loading a file, ``--set`` overrides, validation and dumping.

Validation happens once, here, at the boundary: the file is read by urvel.scenario.yaml_loader (a small regular
UTF-8 file, no duplicate keys, bounded aliases), every number anywhere in it must be finite
(urvel.scenario.badinput), and the mapping is then validated by the models of urvel.scenario.models.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from urvel import __version__
from urvel.scenario.badinput import ScenarioError, blame_override, first_error, nonfinite
from urvel.scenario.bulk import gc_paused
from urvel.scenario.emitter import dump_yaml
from urvel.scenario.models import Event, Scenario, Weights
from urvel.scenario.targets import JointsTarget, MatrixTarget, PoseTarget, Rotation
from urvel.scenario.yaml_loader import describe, parse, read_text

# the models are part of this module's interface (urvel.plan and the tests import them from here)
__all__ = [
    "Event", "JointsTarget", "MatrixTarget", "PoseTarget", "Rotation", "Scenario", "ScenarioError", "Weights",
    "apply_overrides", "dump", "load", "parse_value", "read_yaml", "set_path", "validate", "validate_event",
]  # fmt: skip


def validate(data: object, file: str) -> Scenario:
    """Validate a scenario mapping; raise ScenarioError naming the file and key path."""
    if not isinstance(data, dict):
        raise ScenarioError(file, "", "a scenario must be a YAML mapping")
    return _checked(Scenario, data, file)


def validate_event(data: dict, source: str) -> Event:
    """Validate one schedule event (a live session's change) as a scenario's would be: ScenarioError."""
    return _checked(Event, data, source)


def _checked(model: Any, data: dict, file: str) -> Any:
    """``model`` from ``data``: non-finite numbers, then pydantic's rules, each as one ScenarioError."""
    bad = nonfinite(data)
    if bad is not None:
        raise ScenarioError(file, *bad)
    try:
        with gc_paused():  # thousands of events: urvel.scenario.bulk
            return model.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(file, *first_error(exc, data)) from None


def read_yaml(path: Path) -> Any:
    """Parse a scenario file; a missing, oversized or non-YAML file becomes a ScenarioError."""
    try:
        text = read_text(path)
    except FileNotFoundError:
        raise ScenarioError(str(path), "", "file not found") from None
    except OSError as exc:
        raise ScenarioError(str(path), "", exc.strerror or str(exc)) from None
    except ValueError as exc:
        raise ScenarioError(str(path), "", str(exc)) from None
    try:
        return parse(text)
    except yaml.YAMLError as exc:
        raise ScenarioError(str(path), *describe(exc)) from None


def parse_value(text: str) -> Any:
    """A ``--set`` or ``--values`` item, read as YAML so that numbers, lists and names all work."""
    return parse(text)


def set_path(data: dict, path: str, value: Any) -> None:
    """Set ``a.b.0.c`` inside nested dicts and lists, creating mappings on the way."""
    parts = path.split(".")
    node: Any = data
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if not part:
            raise KeyError(".".join(parts[: i + 1]))
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise KeyError(".".join(parts[: i + 1]))
            if last:
                node[int(part)] = value
            else:
                node = node[int(part)]
        elif isinstance(node, dict):
            if last:
                node[part] = value
            else:
                node = node.setdefault(part, {})
        else:
            raise KeyError(".".join(parts[: i + 1]))


def override_paths(overrides: list[str]) -> list[str]:
    """The key paths that ``--set`` items change, for blaming an error on ``--set``."""
    return [item.partition("=")[0].strip() for item in overrides]


def apply_overrides(data: dict, overrides: list[str], file: str) -> dict:
    """Apply ``path=value`` overrides to a raw scenario mapping, then validate it.

    An error in a key that an override set (or that contains it) is reported as ``--set <key>``.
    """
    for item in overrides:
        path, sep, text = item.partition("=")
        path = path.strip()
        if not sep or not path:
            raise ScenarioError(file, "--set", f"expected path=value, got {item!r}")
        try:
            set_path(data, path, parse_value(text))
        except KeyError as exc:
            raise ScenarioError(file, f"--set {exc.args[0]}", "no such key to set") from None
        except yaml.YAMLError as exc:
            raise ScenarioError(
                file, f"--set {path}", f"cannot read value {text!r}: {describe(exc)[1]}"
            ) from None
    if overrides:
        try:
            validate(data, file)
        except ScenarioError as exc:
            raise blame_override(exc, override_paths(overrides)) from None
    return data


def load(path: Path, overrides: Sequence[str] = ()) -> tuple[Scenario, dict]:
    """Load and validate a scenario file; return the model and the raw mapping it came from."""
    data = read_yaml(path)
    if isinstance(data, dict):
        data = apply_overrides(data, list(overrides), str(path))
    return validate(data, str(path)), data


def dump(scenario: Scenario) -> str:
    """The resolved scenario as YAML, every default filled in, with the urvel version."""
    with gc_paused():  # a mapping per event, alive while the text is made: urvel.scenario.bulk
        data = scenario.model_dump(mode="json", by_alias=True, exclude_none=True)
        data["urvel_version"] = __version__
        return dump_yaml(data)  # PyYAML's text, made without its Python representer (urvel.scenario.emitter)
