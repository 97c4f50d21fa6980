"""Log axes' tick labels as plain text: ``10⁻⁴`` with Unicode superscripts instead of mathtext.

matplotlib labels a log axis with mathtext (``$\\mathdefault{10^{-4}}$``): each distinct label is
parsed by pyparsing (tens of ms, once per process, and every figure is drawn in its own child process,
urvel.analysis.figures.parallel) and drawn glyph by glyph. The same label in plain text, its exponent in
the font's superscript digits, reads the same and costs a text layout; DejaVu Sans, matplotlib's font,
has every glyph used here. A label of any other form stays as matplotlib makes it. Imported by
``base.save`` only, once matplotlib is.
"""

from __future__ import annotations

import re

from matplotlib.ticker import LogFormatterSciNotation  # imported with the figures (it is slow)

_MATH = re.compile(r"\$\\mathdefault\{([^$]*)\}\$")
_SUPERSCRIPT = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")
_PLAIN = re.compile(r"-?[0-9.]*")  # a mantissa, a base or an exponent that has a plain form


def plain(label: str) -> str:
    """``$\\mathdefault{2\\times10^{-3}}$`` → ``2×10⁻³``; a label of any other form as it is."""
    m = _MATH.fullmatch(label)
    if m is None:
        return label
    body = m.group(1)
    times, _, power_part = body.rpartition("\\times")
    base, caret, power = power_part.partition("^")
    power = power.removeprefix("{").removesuffix("}")
    if not all(_PLAIN.fullmatch(p) for p in (times, base, power)) or (caret and not power):
        return label
    mantissa = f"{times}×" if times else ""
    return (mantissa + base).replace("-", "−") + power.translate(_SUPERSCRIPT)


class PlainLogFormatter(LogFormatterSciNotation):
    """matplotlib's log formatter, its labels in plain text."""

    def __call__(self, x, pos=None):
        return plain(super().__call__(x, pos))


def plain_log_labels(fig) -> None:
    """Every log (and symlog) axis of ``fig`` labelled in plain text (``plain``), as it is otherwise."""
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for part in (axis.major, axis.minor):
                if type(part.formatter) is LogFormatterSciNotation:
                    part.formatter.__class__ = PlainLogFormatter  # its state (base, sub-labels) kept
