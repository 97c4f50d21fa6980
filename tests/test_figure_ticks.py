"""Log axes made cheaper to draw (urvel.analysis.figures.ticks): plain labels of the same values, the same ticks drawn."""

import re

import numpy as np
import pytest

from urvel.analysis.figures import base

SUPERSCRIPTS = str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻", "0123456789-")


def value_of(label: str) -> float:
    """The number a plain label reads as: ``2×10⁻³`` → 0.002, ``−10²`` → -100."""
    m = re.fullmatch(r"(−?)(?:([0-9.]+)×)?10([⁻⁰¹²³⁴⁵⁶⁷⁸⁹]+)", label)
    if m is None:
        return float(label.replace("−", "-"))
    sign = -1.0 if m[1] else 1.0
    return sign * float(m[2] or 1) * 10.0 ** int(m[3].translate(SUPERSCRIPTS))


@pytest.mark.parametrize("minor", [False, True])
def test_plain_labels_read_as_the_values_matplotlib_labels(minor):
    """Every label matplotlib's log formatter gives (decades, and 2–9 × a decade for minor ticks) becomes
    text without mathtext that reads as the same number."""
    base.plt()
    from matplotlib.ticker import LogFormatterSciNotation

    from urvel.analysis.figures.ticks import plain

    fmt = LogFormatterSciNotation(labelOnlyBase=False, minor_thresholds=(np.inf, np.inf))  # label all
    values = [m * 10.0**k for k in range(-12, 13) for m in ((2, 3, 5, 9) if minor else (1,))]
    for x in [*values, *(-v for v in values[:3])]:
        label = fmt(x)
        assert label.startswith("$"), label  # matplotlib's own label is mathtext
        text = plain(label)
        assert "$" not in text and "\\" not in text
        assert value_of(text) == pytest.approx(x, rel=1e-9), (label, text)


def test_a_label_of_another_form_is_left_as_it_is():
    """Mathtext that is not a plain number (a symbol, a fraction) is returned unchanged."""
    from urvel.analysis.figures.ticks import plain

    for label in ["$\\alpha$", "$\\mathdefault{\\frac{1}{2}}$", "λ = 0.1", ""]:
        assert plain(label) == label


def _pixels(lean: bool) -> np.ndarray:
    from matplotlib.ticker import LogLocator

    from urvel.analysis.figures.ticks import InViewLogLocator

    fig, (top, bottom) = base.figure("errors.png", 2)
    t = np.linspace(0.0, 10.0, 400)
    top.semilogy(t, np.exp(-2.0 * t) + 1e-9)
    bottom.semilogy(t, 1.0 + 0.5 * np.sin(t))  # within one decade: minor ticks labelled
    if lean:
        for ax in (top, bottom):
            for part in (ax.yaxis.major, ax.yaxis.minor):
                assert type(part.locator) is LogLocator
                part.locator.__class__ = InViewLogLocator
    fig.canvas.draw()
    out = np.asarray(fig.canvas.buffer_rgba()).copy()
    base.plt().close(fig)
    return out


def test_only_the_ticks_in_view_draw_the_same_pixels():
    """A log axis that gets only its ticks in view draws exactly the pixels of matplotlib's own locator."""
    assert np.array_equal(_pixels(lean=True), _pixels(lean=False))


def test_the_locator_drops_only_ticks_outside_the_view():
    """The lean locator's ticks are the full locator's ticks within the view, and fewer of them."""
    base.plt()
    from matplotlib.ticker import LogLocator

    from urvel.analysis.figures.ticks import InViewLogLocator

    fig, (ax,) = base.figure("sigma_min.png", 1)
    ax.semilogy([0.0, 1.0], [3e-7, 2e-1])
    lo, hi = ax.get_ylim()
    full = LogLocator(subs="auto")
    full.set_axis(ax.yaxis)
    lean = LogLocator(subs="auto")
    lean.set_axis(ax.yaxis)
    lean.__class__ = InViewLogLocator
    every, kept = np.asarray(full()), np.asarray(lean())
    inside = every[(every >= lo * (1 - 1e-9)) & (every <= hi * (1 + 1e-9))]
    assert set(inside) <= set(kept) <= set(every)
    assert len(kept) < len(every)
    base.plt().close(fig)


def test_sweep_figures_log_axes_are_labelled_without_mathtext():
    """After lean_log_axes, a figure with log and symlog axes formats no tick label as mathtext."""
    base.plt()
    from urvel.analysis.figures.ticks import lean_log_axes

    fig, (a, b) = base.figure("errors.png", 2, sharex=False)
    a.loglog([1e-3, 1e3], [1e-6, 1.0])
    b.plot([-10.0, 10.0], [1.0, 2.0])
    b.set_xscale("symlog")
    lean_log_axes(fig)
    fig.canvas.draw()
    labels = [t.get_text() for ax in (a, b) for axis in (ax.xaxis, ax.yaxis) for t in axis.get_ticklabels()]
    assert labels and not [s for s in labels if "$" in s]
    base.plt().close(fig)


def test_unlabelled_minor_ticks_drawn_as_one_line_of_marks_are_the_same_pixels():
    """Log axes whose minor ticks have no labels (x and y, over many decades) draw the same pixels when
    lean_log_axes draws those ticks as one line of marks, and no minor tick object is built."""
    base.plt()
    from urvel.analysis.figures.ticks import _marks_of_minor_ticks, lean_log_axes

    def draw(lean: bool):
        fig, (ax,) = base.figure("tradeoff.png", 1)
        ax.loglog([2e-3, 5e4], [3e-7, 0.2], "o-")
        ax.set_ylabel("error [m]")
        if lean:
            for axis in (ax.xaxis, ax.yaxis):  # matplotlib's own labels, for a like-for-like comparison
                assert _marks_of_minor_ticks(axis) is not None
            lean_log_axes(fig)
            for axis in (ax.xaxis, ax.yaxis):
                axis.major.formatter.__class__ = type(axis.major.formatter).__mro__[1]
        fig.canvas.draw()
        minor = len(ax.xaxis.minorTicks) + len(ax.yaxis.minorTicks)
        out = np.asarray(fig.canvas.buffer_rgba()).copy()
        base.plt().close(fig)
        return out, minor

    (lean, n_lean), (full, n_full) = draw(True), draw(False)
    assert np.array_equal(lean, full)
    assert n_full > 20 and n_lean <= 2  # the template tick of each axis only
