"""A small safe parser for angle expressions: ``pi/2``, ``-pi/3``, ``2*pi/3``, ``90deg``, ``1e-3``.

It walks Python's expression grammar (``ast``) and accepts only numbers, ``pi``, the four arithmetic
operators, unary signs and parentheses. Nothing is evaluated by ``eval``. An expression is at most
MAX_CHARS characters, MAX_NODES syntax nodes and MAX_DEPTH levels deep, so neither parsing nor the
walk can exhaust memory or the recursion limit, and its value must be finite.
"""

from __future__ import annotations

import ast
import math
import operator
import re
from collections.abc import Callable

_BINARY: dict[type[ast.operator], Callable[[float, float], float]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
}
_UNARY: dict[type[ast.unaryop], Callable[[float], float]] = {ast.UAdd: operator.pos, ast.USub: operator.neg}
_DEG = re.compile(r"^(?P<expr>.+?)\s*deg$")
MAX_CHARS = 200
MAX_NODES = 100
MAX_DEPTH = 20


class AngleError(ValueError):
    """An angle string that is not a safe arithmetic expression."""


def _value(node: ast.AST, text: str) -> float:
    if (
        isinstance(node, ast.Constant)
        and isinstance(node.value, int | float)
        and not isinstance(node.value, bool)
    ):
        return float(node.value)
    if isinstance(node, ast.Name) and node.id in ("pi", "tau"):
        return math.pi if node.id == "pi" else math.tau
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        left, right = _value(node.left, text), _value(node.right, text)
        if isinstance(node.op, ast.Div) and right == 0:
            raise AngleError(f"division by zero in {text!r}")
        return _BINARY[type(node.op)](left, right)
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        return _UNARY[type(node.op)](_value(node.operand, text))
    raise AngleError(f"cannot parse angle {text!r} (use numbers, pi, + - * / and an optional 'deg' suffix)")


def _check_size(tree: ast.AST, value: str) -> None:
    count, stack = 0, [(tree, 1)]
    while stack:
        node, depth = stack.pop()
        count += 1
        if count > MAX_NODES or depth > MAX_DEPTH:
            raise AngleError(
                f"angle expression {value!r} is too complex (at most {MAX_NODES} terms, {MAX_DEPTH} levels)"
            )
        stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node))


def _finite(number: int | float, value: object) -> float:
    try:
        result = float(number)
    except OverflowError:
        result = math.inf
    if not math.isfinite(result):
        raise AngleError(f"angle {value!r} is not finite")
    return result


def parse_number(value: object) -> float:
    """A finite number, or a safe expression string such as ``pi/2``; a ``deg`` suffix converts degrees to rad."""
    if isinstance(value, bool):
        raise AngleError(f"expected a number, got {value!r}")
    if isinstance(value, int | float):
        return _finite(value, value)
    if not isinstance(value, str):
        raise AngleError(f"expected a number or an angle expression, got {str(value)[:MAX_CHARS]!r}")
    if len(value) > MAX_CHARS:
        raise AngleError(f"angle expression of {len(value)} characters (at most {MAX_CHARS})")
    text = value.strip()
    scale = 1.0
    match = _DEG.match(text)
    if match:
        text, scale = match["expr"], math.pi / 180.0
    try:
        tree = ast.parse(text, mode="eval")
    except (SyntaxError, ValueError):  # ValueError: a NUL character
        raise AngleError(f"cannot parse angle {value!r}") from None
    _check_size(tree, value)
    return _finite(_value(tree.body, value) * scale, value)
