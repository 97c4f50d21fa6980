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

Minor ticks without labels (every log axis over more than a decade or so): ``MinorMarks`` draws their
marks as one line of markers, the marker of matplotlib's own minor tick (its size, width, colour,
direction and transform), at the locations matplotlib would draw, right after the axis (the axis
draws its ticks in its own z-order): the same pixels, without a tick object per mark.

Imported by ``base.save`` only, once matplotlib is.
"""

from __future__ import annotations

import re

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.ticker import LogFormatter, LogFormatterSciNotation, LogLocator, NullFormatter, NullLocator

MARGIN = 1e-3  # of the view's span, in the axis' log coordinates
CLOSE = 1e-10  # matplotlib draws a tick within this share of the view's span beyond it (Axis._update_ticks)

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


def _marks_of_minor_ticks(axis) -> Line2D | None:
    """One line of markers drawing ``axis``' minor ticks as matplotlib would, or None if they have
    labels, grid lines or marks on the other side (then they stay ticks)."""
    locs = axis.get_minorticklocs()  # without those on a major tick, as matplotlib's
    if not len(locs):
        return None
    tick = axis.get_minor_ticks(1)[0]  # the template: the axis' minor tick parameters applied
    if tick.gridline.get_visible() or tick.tick2line.get_visible() or tick.label2.get_visible():
        return None
    if tick.label1.get_visible() and any(axis.minor.formatter.format_ticks(locs)):
        return None
    t = axis.get_transform()
    lo, hi = sorted(t.transform(axis.get_view_interval()))
    with np.errstate(divide="ignore", invalid="ignore"):
        at = t.transform(locs)
    locs = locs[(at >= lo - CLOSE * (hi - lo)) & (at <= hi + CLOSE * (hi - lo))]
    zeros = np.zeros(len(locs))
    xy = (zeros, locs) if axis.axis_name == "y" else (locs, zeros)
    marks = Line2D(*xy)
    marks.update_from(tick.tick1line)
    marks.set(transform=tick.tick1line.get_transform(), clip_on=False, visible=tick.tick1line.get_visible())
    marks.set_zorder(np.nextafter(axis.get_zorder(), np.inf))  # drawn right after the axis
    return marks


def lean_log_axes(fig) -> None:
    """Every log axis of ``fig``: labels in plain text (``plain``), only its ticks in view, and its
    unlabelled minor ticks as one line of marks; symlog axes get the plain labels."""
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for part in (axis.major, axis.minor):
                if type(part.formatter) is LogFormatterSciNotation:
                    part.formatter.__class__ = PlainLogFormatter  # its state (base, sub-labels) kept
                log_labels = isinstance(part.formatter, (LogFormatter, NullFormatter))
                if type(part.locator) is LogLocator and log_labels and axis.get_scale() == "log":
                    part.locator.__class__ = InViewLogLocator
            shared = (ax.get_shared_x_axes() if axis is ax.xaxis else ax.get_shared_y_axes()).get_siblings(ax)
            if len(shared) > 1 or axis.get_scale() != "log":  # a shared axis' locator is its siblings' too
                continue
            if (marks := _marks_of_minor_ticks(axis)) is not None:
                ax.add_artist(marks)
                marks.set_clip_on(False)  # add_artist clips to the panel; a tick mark lies outside it
                axis.set_minor_locator(NullLocator())
