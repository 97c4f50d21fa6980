"""Titles pinned by the fixed layout (urvel.analysis.figures.layout._pin_title): only where matplotlib would not move them."""

import numpy as np

from urvel.analysis.figures import base, layout


def _draw(top_labels: bool, offset: bool, pin: bool):
    """A 2-panel figure with titles; returns (pixels, title heights [px], whether each panel was pinned)."""
    fig, axes = base.figure("metrics.png", 1, 2, sharex=False)
    for k, ax in enumerate(axes):
        y = 1e5 + np.arange(5.0) if offset else np.geomspace(1e-6, 1.0, 5)  # 1e5 + …: an offset text
        ax.plot(np.arange(5.0), y, "o-")
        if not offset:
            ax.set_yscale("log")
        ax.set_title(f"panel {k}")
        if top_labels:
            ax.xaxis.tick_top()
    if pin:
        layout.apply(fig)
    else:
        real = layout._pin_title
        layout._pin_title = lambda fig, ax: None  # matplotlib's own placement, for comparison
        try:
            layout.apply(fig)
        finally:
            layout._pin_title = real
    pinned = [ax._autotitlepos is False for ax in axes]
    fig.canvas.draw()
    heights = [ax.title.get_window_extent().y0 for ax in axes]
    out = np.asarray(fig.canvas.buffer_rgba()).copy()
    base.plt().close(fig)
    return out, heights, pinned


def test_a_pinned_title_draws_the_same_pixels():
    """With ticks at the bottom and no offset text, the titles are pinned, and the figure is pixel for pixel
    the one matplotlib places itself."""
    pixels, heights, pinned = _draw(top_labels=False, offset=False, pin=True)
    own, own_heights, _ = _draw(top_labels=False, offset=False, pin=False)
    assert all(pinned)
    assert heights == own_heights
    assert np.array_equal(pixels, own)


def test_titles_above_top_labels_or_an_offset_are_left_to_matplotlib():
    """Tick labels on top, or an offset text, leave the title to matplotlib (it lifts it over them)."""
    for top_labels, offset in ((True, False), (False, True)):
        pixels, heights, pinned = _draw(top_labels, offset, pin=True)
        own, own_heights, _ = _draw(top_labels, offset, pin=False)
        assert not any(pinned), (top_labels, offset)
        assert heights == own_heights and np.array_equal(pixels, own)


def test_pinning_above_top_labels_would_have_moved_the_title():
    """The guard matters: with tick labels on top, matplotlib lifts the title above where a pin keeps it."""
    fig, (ax,) = base.figure("tradeoff.png", 1)
    ax.plot([0.0, 1.0], [0.0, 1.0])
    ax.set_title("title")
    ax.xaxis.tick_top()
    fig.canvas.draw()
    lifted = ax.title.get_window_extent().y0
    ax._autotitlepos = False
    ax.title.set_y(1.0)
    fig.canvas.draw()
    assert ax.title.get_window_extent().y0 < lifted
    base.plt().close(fig)
