"""Reading scenario YAML safely: a small regular UTF-8 file, no duplicate keys, bounded alias expansion.

A scenario is a few hundred values. Anything far larger is refused before it can hang or exhaust the
process: the file is checked with ``stat`` before it is opened (a FIFO or a device is never read), its
size is capped, and the composed YAML graph is measured with every alias expanded (nested anchors can
otherwise grow a 1 KB file into gigabytes of values) before one Python object is built.
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path
from typing import Any

import yaml
from yaml.nodes import MappingNode, Node, SequenceNode

MAX_FILE_BYTES = 1_000_000  # a shipped scenario is about 2 KB
MAX_VALUES = 20_000  # YAML nodes, every alias expanded; a scenario has a few hundred
MAX_DEPTH = 50  # nesting levels, aliases expanded


class YamlLimit(yaml.MarkedYAMLError):
    """A well-formed YAML document that urvel refuses: a duplicate key, too many values, too deep."""


_TOO_MANY = f"more than {MAX_VALUES} values"


# YAML 1.1 wants a dot in floats, so PyYAML reads 1e-3 as a string. This resolver reads it as a float.
class _Loader(yaml.SafeLoader):
    def __init__(self, stream: str):
        super().__init__(stream)
        self._depth = 0
        self._nodes = 0

    def compose_node(self, parent: Node | None, index: Any) -> Node:
        # PyYAML composes recursively: bound the nesting before Python's own recursion limit is
        # reached, and stop a long document early (pure-Python parsing costs tens of µs a node)
        self._depth += 1
        self._nodes += 1
        try:
            if self._depth > MAX_DEPTH or self._nodes > MAX_VALUES:
                mark = self.peek_event().start_mark
                what = f"nested deeper than {MAX_DEPTH} levels" if self._depth > MAX_DEPTH else _TOO_MANY
                raise YamlLimit(problem=what, problem_mark=mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+][0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def _children(node: Node) -> list[Node]:
    if isinstance(node, SequenceNode):
        return list(node.value)
    if isinstance(node, MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def _check_duplicates(node: MappingNode) -> None:
    seen: set[tuple[str, str]] = set()
    for key, _ in node.value:
        if not isinstance(key, yaml.ScalarNode) or key.tag == "tag:yaml.org,2002:merge":
            continue  # a merge key (<<) may be overridden by the mapping's own keys
        ident = (key.tag, key.value)
        if ident in seen:
            raise YamlLimit(problem=f"duplicate key {key.value!r}", problem_mark=key.start_mark)
        seen.add(ident)


def _measure(root: Node) -> None:
    """Refuse duplicate keys, recursive aliases, and graphs that expand past MAX_VALUES or MAX_DEPTH.

    Iterative, and each node is measured once (an alias is the same node object), so a graph that would
    expand to 2⁶⁰ values costs only its own size to measure.
    """
    size: dict[int, int] = {}
    depth: dict[int, int] = {}
    on_path: set[int] = set()
    stack: list[tuple[Node, bool]] = [(root, False)]
    while stack:
        node, finished = stack.pop()
        key = id(node)
        kids = _children(node)
        if finished:
            on_path.discard(key)
            size[key] = 1 + sum(size[id(k)] for k in kids)
            depth[key] = 1 + max((depth[id(k)] for k in kids), default=0)
            if size[key] > MAX_VALUES:
                raise YamlLimit(
                    problem=f"{_TOO_MANY} once its aliases are expanded", problem_mark=node.start_mark
                )
            if depth[key] > MAX_DEPTH:
                raise YamlLimit(
                    problem=f"nested deeper than {MAX_DEPTH} levels once its aliases are expanded",
                    problem_mark=node.start_mark,
                )
            continue
        if key in size:
            continue
        if key in on_path:
            raise YamlLimit(problem="an alias refers to its own anchor", problem_mark=node.start_mark)
        if isinstance(node, MappingNode):
            _check_duplicates(node)
        on_path.add(key)
        stack.append((node, True))
        stack.extend((k, False) for k in kids if id(k) not in size)


def parse(text: str) -> Any:
    """One YAML document → Python values; raises yaml.YAMLError (YamlLimit for what urvel refuses)."""
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _measure(node)
        return loader.construct_document(node)
    finally:
        loader.dispose()


def describe(exc: yaml.YAMLError) -> tuple[str, str]:
    """(where, what) for a YAML error: ``line 3, column 26`` and a one-line description."""
    if isinstance(exc, yaml.MarkedYAMLError):
        mark = exc.problem_mark or exc.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        if isinstance(exc, YamlLimit):
            return where, str(exc.problem)
        what = exc.problem or exc.context
        if exc.context and str(exc.problem).startswith("but "):  # "but found another document"
            what = f"{exc.context}, {exc.problem}"
        return where, f"YAML syntax error: {what}"
    if isinstance(exc, yaml.reader.ReaderError):
        code = exc.character if isinstance(exc.character, int) else ord(exc.character)
        return f"character {exc.position + 1}", f"character #x{code:04x} is not allowed in YAML"
    return "", f"YAML error: {' '.join(str(exc).split())}"


def _kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def _check_stat(st: os.stat_result) -> str | None:
    if not stat.S_ISREG(st.st_mode):
        return f"not a regular file ({_kind(st.st_mode)})"
    if st.st_size > MAX_FILE_BYTES:
        return f"file is {st.st_size} bytes; a scenario is at most {MAX_FILE_BYTES} bytes"
    return None


def read_text(path: Path) -> str:
    """The file's text; raises OSError, or ValueError saying why it is not a small UTF-8 YAML file.

    stat first, then open non-blocking and stat the open file again: a FIFO never blocks the open,
    a device is never read, and a file swapped after the first stat is still caught.
    """
    problem = _check_stat(os.stat(path))
    if problem:
        raise ValueError(problem)
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    with os.fdopen(fd, "rb") as f:
        problem = _check_stat(os.fstat(fd))
        if problem:
            raise ValueError(problem)
        data = f.read(MAX_FILE_BYTES + 1)
    if len(data) > MAX_FILE_BYTES:
        raise ValueError(f"file is over {MAX_FILE_BYTES} bytes; a scenario is at most {MAX_FILE_BYTES} bytes")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})") from None
