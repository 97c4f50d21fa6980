"""Scalars and flow collections as scenario.yaml writes them (urvel.scenario.emitter): the text PyYAML
would write for each, a flow collection's body on one line, and a long list's bodies made column by
column (a schedule's thousands of events).

A string is written as PyYAML writes it alone in the same context (a block value, a flow item, a block
key or a flow key), asked once per string and context and cached; numbers, booleans and null as
SafeRepresenter writes them. What is not restated here raises Unsupported: PyYAML then writes the whole
document.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from functools import lru_cache
from itertools import chain, compress
from operator import itemgetter
from typing import Any

import yaml

WIDTH = 120  # yaml.dump's width: a flow collection breaks before an item past this column
INDENT = 2
_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)  # libyaml's emitter when present (the same text)
CONTAINERS = (dict, list)

# contexts of a string: (flow, key); each is asked of PyYAML as a tiny document, its text cut out of it
BLOCK, FLOW, BLOCK_KEY, FLOW_KEY = 0, 1, 2, 3
_PROBES = {  # context: (document holding the string s, the text before it, the text after it)
    BLOCK: (lambda s: [s, []], "- ", "\n- []\n"),
    FLOW: (lambda s: [s], "[", "]\n"),
    BLOCK_KEY: (lambda s: {s: []}, "", ": []\n"),
    FLOW_KEY: (lambda s: {s: 0}, "{", ": 0}\n"),
}


class Unsupported(Exception):
    """Data whose text this module does not restate: PyYAML writes the whole document."""


def pyyaml_dump(data: Any) -> str:
    """The reference: PyYAML's own text of ``data`` (the options scenario.yaml has always used)."""
    return yaml.dump(data, Dumper=_DUMPER, sort_keys=False, default_flow_style=None, width=WIDTH)


@lru_cache(maxsize=4096)
def _string(s: str, context: int) -> str | None:
    """PyYAML's text of the string ``s`` in ``context``, or None if it spans lines or is a complex key."""
    make, before, after = _PROBES[context]
    text = pyyaml_dump(make(s))
    if not (text.startswith(before) and text.endswith(after)):
        return None
    out = text[len(before) : len(text) - len(after)]
    if not out or "\n" in out or out.startswith("? "):  # "? ": a complex key (multi-line, long)
        return None
    return out


def _float(x: float) -> str:
    """SafeRepresenter.represent_float: repr, lower case, '1e+17' as '1.0e+17', .inf, .nan."""
    text = repr(x)
    if "e" not in text and "n" not in text:  # the common case: digits and a point
        return text
    if x != x:
        return ".nan"
    if x in (float("inf"), float("-inf")):
        return ".inf" if x > 0 else "-.inf"
    text = text.lower()
    return text.replace("e", ".0e", 1) if "." not in text else text


def scalar(value: Any, context: int) -> str:
    """A scalar's text in ``context``; Unsupported for anything that is not a plain scalar."""
    kind = type(value)
    if kind is float:
        return _float(value)
    if kind is str:
        text = _string(value, context)
        if text is None:
            raise Unsupported(value)
        return text
    if kind is bool:
        return "true" if value else "false"
    if kind is int:
        return str(value)
    if value is None:
        return "null"
    raise Unsupported(kind)


MIN_COLUMN = 64  # mappings of one shape made column by column (flow_bodies), at least this many
_FLOW_KEYS: dict[str, str] = {}  # a flow mapping's string keys, as written (a few field names)


def _flow_key(k: Any) -> str:
    text = scalar(k, FLOW_KEY)
    if type(k) is str and len(_FLOW_KEYS) < 4096:
        _FLOW_KEYS[k] = text
    return text


def _flow_value(v: Any) -> str:
    return _float(v) if type(v) is float else scalar(v, FLOW)


def flow_body(value: dict | list) -> str | None:
    """A collection's items as one flow line (``a: 1, b: 2``), or None if one is a container."""
    if not isinstance(value, dict):
        if any(type(v) in CONTAINERS for v in value):
            return None
        return ", ".join(map(_flow_value, value))
    parts = []
    for k, v in value.items():
        if type(v) in CONTAINERS:
            return None
        key = _FLOW_KEYS.get(k) if type(k) is str else None
        parts.append(f"{key or _flow_key(k)}: {_flow_value(v)}")
    return ", ".join(parts)


def flow_bodies(items: list) -> list[str | None]:
    """``flow_body`` of each container of ``items`` (None for a scalar). A long list of mappings (a
    schedule's thousands of events) has a few shapes (``{at, lambda}``, ``{at, target}``): the mappings
    of a common shape are made column by column, the values of one key written together."""
    if len(items) < MIN_COLUMN or set(map(type, items)) != {dict}:
        return [flow_body(v) if type(v) in CONTAINERS else None for v in items]
    shapes = list(map(tuple, items))  # each mapping's keys
    common = [keys for keys, n in Counter(shapes).items() if n >= MIN_COLUMN]
    # string keys only: 1 == True, so mappings keyed 1 and True would share a shape, not a text
    if not common or set(map(type, chain.from_iterable(items))) != {str}:
        return list(map(flow_body, items))
    bodies: list[str | None] = [None] * len(items)
    rest = [True] * len(items)  # the mappings of a rare shape, made one by one
    for keys in common:
        mask = list(map(keys.__eq__, shapes))
        texts = _mapping_bodies(keys, list(compress(items, mask)))
        for i, text in zip(compress(range(len(items)), mask), texts, strict=True):
            bodies[i], rest[i] = text, False
    for i in compress(range(len(items)), rest):
        bodies[i] = flow_body(items[i])
    return bodies


def _mapping_bodies(keys: tuple[str, ...], members: list[dict]) -> list[str | None]:
    """``flow_body`` of mappings that all have ``keys``, in that order."""
    if not keys:
        return [""] * len(members)
    columns = [list(map(itemgetter(k), members)) for k in keys]
    parts = []
    for k, column in zip(keys, columns, strict=True):
        prefix = f"{_FLOW_KEYS.get(k) or _flow_key(k)}: "
        parts.append([None if t is None else prefix + t for t in _column_texts(column)])
    rows = zip(*parts, strict=True)
    if any(None in p for p in parts):
        return [None if None in row else ", ".join(row) for row in rows]
    return list(map(", ".join, rows))


def _column_texts(column: list) -> Sequence[str | None]:
    """Each value's text as a flow item, None for a container (its mapping is then written in block style)."""
    kinds = set(map(type, column))
    if kinds == {float}:
        distinct = set(column)  # a λ set again and again: each value written once
        if 2 * len(distinct) < len(column) and 0.0 not in distinct:  # 0.0 == -0.0, a key for both
            texts = {x: _flow_value(x) for x in distinct}
            return list(map(texts.__getitem__, column))
        text = repr(column)  # '[0.005, 0.015]': each float's repr, made in one call
        if "e" not in text and "n" not in text:
            return text[1:-1].split(", ")
    if kinds & {dict, list}:
        return [None if type(v) in CONTAINERS else _flow_value(v) for v in column]
    return list(map(_flow_value, column))
