"""Log axes, made cheaper to draw and the same to see: plain-text labels, and only the ticks in view.

Labels: ``10⁻⁴`` with Unicode superscripts instead of mathtext.

matplotlib labels a log axis with mathtext (``$\\mathdefault{10^{-4}}$``): each distinct label is
parsed by pyparsing (tens of ms, once per process, and every figure is drawn in its own child process,
urvel.analysis.figures.parallel) and drawn glyph by glyph. The same label in plain text, its exponent in
the font's superscript digits, reads the same and costs a text layout; DejaVu Sans, matplotlib's font,
has every glyph used here. A label of any other form stays as matplotlib makes it.

Ticks: a log locator gives every tick of the decades around the view, eight minor ones per decade, and
matplotlib builds a tick (five artists) for each before it drops those outside the view: over half of
the ticks of a figure. ``InViewLogLocator`` gives only those within the view, widened by ``MARGIN`` of
its span in log coordinates (matplotlib keeps those within 1e-10 of it), so the same ticks are drawn.
A log formatter reads the view, not the ticks, so the labels are the same too.

Imported by ``base.save`` only, once matplotlib is.
"""

from __future__ import annotations

import re

import numpy as np
from matplotlib.ticker import LogFormatter, LogFormatterSciNotation, LogLocator, NullFormatter

MARGIN = 1e-3  # of the view's span, in the axis' log coordinates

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


class InViewLogLocator(LogLocator):
    """matplotlib's log locator, without the ticks outside the view (see above)."""

    def __call__(self):
        locs = np.asarray(super().__call__(), dtype=float)
        lo, hi = sorted(np.log10(np.clip(self.axis.get_view_interval(), 1e-300, None)))
        margin = MARGIN * max(hi - lo, 1e-12)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.log10(locs)
        return locs[(t >= lo - margin) & (t <= hi + margin)]


def lean_log_axes(fig) -> None:
    """Every log axis of ``fig``: labels in plain text (``plain``), and only its ticks in view; symlog
    axes get the plain labels."""
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for part in (axis.major, axis.minor):
                if type(part.formatter) is LogFormatterSciNotation:
                    part.formatter.__class__ = PlainLogFormatter  # its state (base, sub-labels) kept
                log_labels = isinstance(part.formatter, (LogFormatter, NullFormatter))
                if type(part.locator) is LogLocator and log_labels and axis.get_scale() == "log":
                    part.locator.__class__ = InViewLogLocator
