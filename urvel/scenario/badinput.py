"""Bad input: the error that names a file and a key path, and how each kind of failure gets its key.

Every refusal of a scenario, an override or a sweep value ends as a ScenarioError (urvel.errors): one
line on stderr, exit code 2. The key path is the one the user wrote (``targets.t1.joints.0``), never
pydantic's internal names for union members, and a value given by ``--set`` is blamed on ``--set``.
"""

from __future__ import annotations

import math
import re
import sys
from itertools import chain
from typing import Any

from pydantic import ValidationError

from urvel.errors import ScenarioError  # re-exported: the error is defined with the others

# The tags of the scenario's discriminated unions (urvel.scenario.fields, urvel.scenario.targets): pydantic puts them in an
# error's location.
UNION_TAGS = {
    "<joints>",
    "<pose>",
    "<matrix>",
    "<constant>",
    "<adaptive>",
    "<sdls>",
    "<kappa>",
    "<diagonal>",
    "<3x3>",
    "<one>",
    "<each>",
    "<name>",
}


class Located(ValueError):
    """A model-level error that knows its key path (pydantic would report it at the model's root)."""

    def __init__(self, loc: tuple[str | int, ...], what: str):
        super().__init__(what)
        self.loc, self.what = loc, what


def key_path(loc: tuple[str | int, ...], data: Any) -> str:
    """``targets.t1.joints.0`` from a pydantic location, without the union tags.

    A tag is dropped only where the input has no such key, so a user's own key is never mistaken for one.
    """
    parts, node = [], data
    for p in loc:
        if isinstance(node, dict) and p in node:
            node = node[p]
        elif isinstance(node, list) and isinstance(p, int) and 0 <= p < len(node):
            node = node[p]
        elif isinstance(p, str) and p in UNION_TAGS:
            continue
        else:
            node = None
        parts.append(str(p))
    return ".".join(parts)


def first_error(exc: ValidationError, data: Any) -> tuple[str, str]:
    """(key path, message) of the first error pydantic reports on ``data``."""
    err = exc.errors()[0]
    ctx_error = (err.get("ctx") or {}).get("error")
    if isinstance(ctx_error, Located):
        return ".".join(str(p) for p in ctx_error.loc), ctx_error.what
    msg = err["msg"]
    for prefix in ("Value error, ", "Assertion failed, "):
        msg = msg.removeprefix(prefix)
    if err["type"] == "extra_forbidden":
        msg = "unknown key"
    msg = re.sub(r" or instance of \w+$", "", msg)  # "a valid dictionary or instance of RobotSpec"
    return key_path(tuple(err["loc"]), data), msg


_OTHER = (str, bool, type(None))  # what a YAML file holds besides numbers and containers
_FLOAT_MAX = sys.float_info.max


def _plainly_finite(value: Any) -> bool:
    """True if ``value`` holds only finite floats, ints within the float range, strings, booleans and
    None: a quick walk without key paths (a schedule of thousands of events). False means "look closer"."""
    kind = type(value)
    if kind is float:
        return math.isfinite(value)
    if kind is dict:
        return _all_finite(list(value.values()))
    if kind is list:
        if value and set(map(type, value)) == {dict}:  # a schedule: its mappings' values all at once
            return _all_finite(list(chain.from_iterable(map(dict.values, value))))
        return _all_finite(value)
    if kind is int:
        return -_FLOAT_MAX <= value <= _FLOAT_MAX
    return kind in _OTHER


def _all_finite(values: list) -> bool:
    """_plainly_finite of each value: the numbers checked together, the containers one by one."""
    floats = [v for v in values if type(v) is float]
    ints = [v for v in values if type(v) is int]
    try:  # a sum of finite floats is finite, or it overflows (then the walk looks closer)
        if floats and not math.isfinite(math.fsum(floats)):
            return False
    except (OverflowError, ValueError):  # fsum: an intermediate overflow; inf + -inf
        return False
    if ints and not (-_FLOAT_MAX <= min(ints) and max(ints) <= _FLOAT_MAX):
        return False
    rest = [v for v in values if type(v) is not float and type(v) is not int]
    return all(map(_plainly_finite, rest))


def nonfinite(data: Any) -> tuple[str, str] | None:
    """(key path, what) of the first number in a raw mapping that is not a finite float, else None.

    It walks everything, unknown keys and the sweep: section too, so NaN and inf never reach a model,
    a loop or a file, whatever field they sit in.
    """
    try:
        if _plainly_finite(data):
            return None
    except RecursionError:  # a mapping nested thousands deep (from the API): the walk below has no limit
        pass
    return first_nonfinite(data)


def first_nonfinite(data: Any) -> tuple[str, str] | None:
    """nonfinite's answer, by a walk that builds every key path (and has no depth limit)."""
    stack: list[tuple[str, Any]] = [("", data)]
    while stack:
        path, value = stack.pop()
        if isinstance(value, float) and not math.isfinite(value):
            return path, f"must be a finite number, got {value}"
        if isinstance(value, int) and not isinstance(value, bool) and abs(value) > sys.float_info.max:
            return path, "must be a finite number, got an integer beyond the float range"
        if isinstance(value, dict):
            items = list(value.items())
        elif isinstance(value, list | tuple):
            items = list(enumerate(value))
        else:
            continue
        stack.extend((f"{path}.{k}" if path else str(k), v) for k, v in reversed(items))
    return None


def _parts(path: str) -> list[str]:
    return path.split(".")


def blame_override(exc: ScenarioError, paths: list[str]) -> ScenarioError:
    """The same error blamed on ``--set <path>`` when its key is inside, or contains, an overridden path."""
    key = exc.key
    if not key or key.startswith(("--", "line ", "character ")):
        return exc
    for path in reversed(paths):  # the last override of a key is the one that counts
        a, b = _parts(key), _parts(path)
        if a[: len(b)] == b or b[: len(a)] == a:
            return ScenarioError(exc.file, f"--set {key if len(a) >= len(b) else path}", exc.what)
    return exc
