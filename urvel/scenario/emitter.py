"""scenario.yaml's text, byte for byte PyYAML's ``yaml.dump(data, Dumper=CSafeDumper, sort_keys=False,
default_flow_style=None, width=120)``, without PyYAML's Python representer (≈100 µs an event).

It handles the plain data a resolved scenario is: dict, list, str, int, float, bool and None. The layout
is libyaml's emitter, restated for that data: a collection whose items are all scalars is written in
flow style (``[1.0, 2.0]``, ``{at: 0.5, lambda: 0.05}``), any other in block style (a list inside a
mapping unindented); a flow collection breaks its line before an item when the column is past
``WIDTH``, continuing at its indent + 2. Numbers, booleans and null are written as SafeRepresenter
writes them; a string is written as PyYAML writes it alone in the same context (a block value, a
flow item, a block key or a flow key), asked once per string and context and cached.

What this does not restate falls back to PyYAML for the whole document (``Unsupported``): a string
that PyYAML would fold onto a second line (a space past column ``WIDTH``, a line break, a key too long
for a simple key), a container met twice (PyYAML writes an anchor), or a type other than those above.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import yaml

WIDTH = 120  # yaml.dump's width: a flow collection breaks before an item past this column
INDENT = 2
_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)  # libyaml's emitter when present (the same text)
_CONTAINERS = (dict, list)
_BRACKETS = {dict: ("{", "}"), list: ("[", "]")}

# contexts of a string: (flow, key); each is asked of PyYAML as a tiny document, its text cut out of it
_BLOCK, _FLOW, _BLOCK_KEY, _FLOW_KEY = 0, 1, 2, 3
_PROBES = {  # context: (document holding the string s, the text before it, the text after it)
    _BLOCK: (lambda s: [s, []], "- ", "\n- []\n"),
    _FLOW: (lambda s: [s], "[", "]\n"),
    _BLOCK_KEY: (lambda s: {s: []}, "", ": []\n"),
    _FLOW_KEY: (lambda s: {s: 0}, "{", ": 0}\n"),
}


class Unsupported(Exception):
    """Data whose text this module does not restate: PyYAML writes the whole document."""


def pyyaml_dump(data: Any) -> str:
    """The reference: PyYAML's own text of ``data`` (the options scenario.yaml has always used)."""
    return yaml.dump(data, Dumper=_DUMPER, sort_keys=False, default_flow_style=None, width=WIDTH)


def emit(data: Any) -> str:
    """``pyyaml_dump(data)``'s text, made here; Unsupported where this module does not restate it."""
    return _Writer().document(data)


def dump_yaml(data: Any) -> str:
    """``pyyaml_dump(data)``, the same text, in a fraction of the time for plain data."""
    try:
        return emit(data)
    except Unsupported:
        return pyyaml_dump(data)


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


_FLOW_KEYS: dict[str, str] = {}  # a flow mapping's string keys, as written (a few field names)


def _flow_key(k: Any) -> str:
    text = scalar(k, _FLOW_KEY)
    if type(k) is str and len(_FLOW_KEYS) < 4096:
        _FLOW_KEYS[k] = text
    return text


def _flow_value(v: Any) -> str:
    if type(v) is float:  # _float's common case inline: every number of a schedule comes here
        text = repr(v)
        return text if "e" not in text and "n" not in text else _float(v)
    return scalar(v, _FLOW)


def _flow_body(value: dict | list) -> str | None:
    """A collection's items as one flow line (``a: 1, b: 2``), or None if one is a container."""
    if not isinstance(value, dict):
        if any(type(v) in _CONTAINERS for v in value):
            return None
        return ", ".join(map(_flow_value, value))
    parts = []
    for k, v in value.items():  # written out, not by calls per item: this runs for every event
        kind = type(v)
        if kind is dict or kind is list:
            return None
        text = repr(v) if kind is float else scalar(v, _FLOW)
        if kind is float and ("e" in text or "n" in text):
            text = _float(v)
        key = _FLOW_KEYS.get(k) if type(k) is str else None
        parts.append(f"{key or _flow_key(k)}: {text}")
    return ", ".join(parts)


class _Writer:
    """The emitter's state: the text so far, its column, and whether it ends in white space or indentation."""

    def __init__(self) -> None:
        self.out: list[str] = []
        self.column = 0
        self.whitespace = True  # the last thing written was a space, a line break or an opening bracket
        self.indention = True  # nothing but indentation on this line so far
        self.seen: set[int] = set()  # containers already written (a second meeting would be an alias)

    def document(self, data: Any) -> str:
        if type(data) not in _CONTAINERS:  # a bare scalar: PyYAML ends that document with '...'
            raise Unsupported(type(data))
        self.node(data, None, mapping_value=False)
        self.indent_to(0)
        return "".join(self.out)

    def indent_to(self, indent: int) -> None:
        if not self.indention or self.column > indent or (self.column == indent and not self.whitespace):
            self.out.append("\n")
            self.column, self.whitespace, self.indention = 0, True, True
        if self.column < indent:
            self.out.append(" " * (indent - self.column))
            self.column, self.whitespace = indent, True

    def indicator(self, text: str, before_space: bool, whitespace: bool = False, indention: bool = False):
        if before_space and not self.whitespace:
            text = " " + text
        self.out.append(text)
        self.column += len(text)
        self.whitespace, self.indention = whitespace, self.indention and indention

    def text(self, text: str, breakable: bool = True) -> None:
        """A scalar's text; PyYAML would break it at a space past WIDTH, which is left to PyYAML."""
        if not self.whitespace:
            self.out.append(" ")
            self.column += 1
        if breakable and " " in text and self.column + text.rfind(" ") > WIDTH:
            raise Unsupported(text)
        self.out.append(text)
        self.column += len(text)
        self.whitespace = self.indention = False

    def node(self, value: Any, indent: int | None, mapping_value: bool) -> None:
        kind = type(value)
        if kind is not dict and kind is not list:
            self.text(scalar(value, _BLOCK))
            return
        self.remember(value)
        body = _flow_body(value)
        if body is not None:
            self.flow(value, body, INDENT if indent is None else indent + INDENT)
        else:
            self.block(value, indent, mapping_value)

    def remember(self, value: dict | list) -> None:
        n = len(self.seen)
        self.seen.add(id(value))
        if len(self.seen) == n:
            raise Unsupported("a container met twice")

    def block(self, value: dict | list, indent: int | None, mapping_value: bool) -> None:
        if isinstance(value, dict):
            self.block_mapping(value, 0 if indent is None else indent + INDENT)
        else:
            unindented = mapping_value and not self.indention  # a list inside a mapping: `- ` under its key
            self.block_sequence(value, 0 if indent is None else indent if unindented else indent + INDENT)

    def block_mapping(self, value: dict, indent: int) -> None:
        for k, v in value.items():
            self.indent_to(indent)
            self.text(scalar(k, _BLOCK_KEY), breakable=False)
            self.indicator(":", False)
            self.node(v, indent, mapping_value=True)

    def block_sequence(self, value: list, indent: int) -> None:
        dash = "\n" + " " * indent + "- "
        for v in value:
            kind = type(v)
            if kind in _CONTAINERS and not self.indention:  # the schedule's events: one line each
                self.remember(v)
                body = _flow_body(v)
                if body is not None and indent + 3 + len(body) <= WIDTH:
                    opening, closing = _BRACKETS[kind]
                    self.out.append(f"{dash}{opening}{body}{closing}")
                    self.column, self.whitespace = indent + 4 + len(body), False
                    continue
                self.indent_to(indent)
                self.indicator("-", True, indention=True)
                if body is None:
                    self.block(v, indent, mapping_value=False)
                else:
                    self.flow(v, body, indent + INDENT)
                continue
            self.indent_to(indent)
            self.indicator("-", True, indention=True)
            self.node(v, indent, mapping_value=False)

    def flow(self, value: dict | list, body: str, indent: int) -> None:
        """A collection of scalars on one line, broken before an item past WIDTH."""
        is_dict = type(value) is dict
        self.indicator("{" if is_dict else "[", True, whitespace=True)
        if self.column + len(body) <= WIDTH:  # no column past WIDTH: no break, nor inside a string
            if body:
                self.out.append(body)
                self.column += len(body)
                self.whitespace = False
        else:
            self.flow_items(value, is_dict, indent)
        self.indicator("}" if is_dict else "]", False)

    def flow_items(self, value: dict | list, is_dict: bool, indent: int) -> None:
        """The items one by one, as libyaml writes them when the line runs past WIDTH."""
        for i, item in enumerate(value):
            if i:
                self.indicator(",", False)
            if self.column > WIDTH:
                self.indent_to(indent)
            if is_dict:
                self.text(scalar(item, _FLOW_KEY), breakable=False)
                self.indicator(":", False)
                self.text(scalar(value[item], _FLOW))
            else:
                self.text(scalar(item, _FLOW))
