"""A small safe parser for angle expressions: ``pi/2``, ``-pi/3``, ``2*pi/3``, ``90deg``, ``1e-3``.

It walks Python's expression grammar (``ast``) and accepts only numbers, ``pi``, the four arithmetic
operators, unary signs and parentheses. Nothing is evaluated by ``eval``.
"""

from __future__ import annotations

import ast
import math
import operator
import re

_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv}
_UNARY = {ast.UAdd: operator.pos, ast.USub: operator.neg}
_DEG = re.compile(r"^(?P<expr>.+?)\s*deg$")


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


def parse_number(value: object) -> float:
    """A number, or a safe expression string such as ``pi/2``; ``deg`` suffix converts degrees to rad."""
    if isinstance(value, bool):
        raise AngleError(f"expected a number, got {value!r}")
    if isinstance(value, int | float):
        return float(value)
    if not isinstance(value, str):
        raise AngleError(f"expected a number or an angle expression, got {value!r}")
    text = value.strip()
    scale = 1.0
    match = _DEG.match(text)
    if match:
        text, scale = match["expr"], math.pi / 180.0
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError:
        raise AngleError(f"cannot parse angle {value!r}") from None
    result = _value(tree.body, value) * scale
    if not math.isfinite(result):
        raise AngleError(f"angle {value!r} is not finite")
    return result
