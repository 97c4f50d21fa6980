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

from typing import Any

from urvel.scenario.flow import (
    BLOCK,
    BLOCK_KEY,
    CONTAINERS,
    FLOW,
    FLOW_KEY,
    INDENT,
    WIDTH,
    Unsupported,
    flow_bodies,
    flow_body,
    pyyaml_dump,
    scalar,
)

__all__ = ["Unsupported", "dump_yaml", "emit", "pyyaml_dump"]


def emit(data: Any) -> str:
    """``pyyaml_dump(data)``'s text, made here; Unsupported where this module does not restate it."""
    return _Writer().document(data)


def dump_yaml(data: Any) -> str:
    """``pyyaml_dump(data)``, the same text, in a fraction of the time for plain data."""
    try:
        return emit(data)
    except Unsupported:
        return pyyaml_dump(data)


class _Writer:
    """The emitter's state: the text so far, its column, and whether it ends in white space or indentation."""

    def __init__(self) -> None:
        self.out: list[str] = []
        self.column = 0
        self.whitespace = True  # the last thing written was a space, a line break or an opening bracket
        self.indention = True  # nothing but indentation on this line so far
        self.seen: set[int] = set()  # containers already written (a second meeting would be an alias)

    def document(self, data: Any) -> str:
        if type(data) not in CONTAINERS:  # a bare scalar: PyYAML ends that document with '...'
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
            self.text(scalar(value, BLOCK))
            return
        self.remember([value])
        self.container(value, flow_body(value), indent, mapping_value)

    def container(self, value: dict | list, body: str | None, indent: int | None, mapping_value: bool):
        """A collection (already remembered), in flow style if its ``body`` is a line of scalars."""
        if body is not None:
            self.flow(value, body, INDENT if indent is None else indent + INDENT)
        else:
            self.block(value, indent, mapping_value)

    def remember(self, values: list) -> None:
        """Note the containers ``values``; Unsupported if one was met before (PyYAML writes an alias)."""
        n = len(self.seen)
        self.seen.update(map(id, values))
        if len(self.seen) != n + len(values):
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
            self.text(scalar(k, BLOCK_KEY), breakable=False)
            self.indicator(":", False)
            self.node(v, indent, mapping_value=True)

    def block_sequence(self, value: list, indent: int) -> None:
        dash, room = "\n" + " " * indent + "- ", WIDTH - 3 - indent
        bodies = flow_bodies(value)  # all at once, column by column: a schedule's thousands of events
        self.remember([v for v in value if type(v) in CONTAINERS])
        out = self.out
        lines = [b for b in bodies if b is not None]
        if not self.indention and len(lines) == len(value) and max(map(len, lines), default=room) <= room:
            if set(map(type, value)) == {dict}:  # every item a line of its own, in flow style
                out.append(f"{dash}{{" + f"}}{dash}{{".join(lines) + "}")
                self.column, self.whitespace = indent + 4 + len(lines[-1]), False
                return
        for v, body in zip(value, bodies, strict=True):
            if body is not None and len(body) <= room and not self.indention:  # an event: a line each
                out.append(f"{dash}{{{body}}}" if type(v) is dict else f"{dash}[{body}]")
                self.column, self.whitespace = indent + 4 + len(body), False
                continue
            self.indent_to(indent)
            self.indicator("-", True, indention=True)
            if type(v) in CONTAINERS:
                self.container(v, body, indent, mapping_value=False)
            else:
                self.text(scalar(v, BLOCK))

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
                self.text(scalar(item, FLOW_KEY), breakable=False)
                self.indicator(":", False)
                self.text(scalar(value[item], FLOW))
            else:
                self.text(scalar(item, FLOW))
