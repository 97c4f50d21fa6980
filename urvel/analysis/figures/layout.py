"""A fixed layout: the room each figure's text needs, measured once, then the panels placed by it.

matplotlib's constrained layout runs two passes per draw, each building every tick of every axis to
measure its labels, and savefig draws twice with it: over half of a figure's cost. Here only the text
around the panels takes room, each piece measured from its string and font (matplotlib caches the
metrics, which the draw then reuses), the tick labels from each axis' locator and formatter, so that
no tick is built before the one draw:

    left   = widest(y tick labels) + tick + y label   of the first column's panels, + PAD
    wspace = the same for the other columns;  top = the first row's titles, + PAD
    bottom = x tick labels + tick + x label of the last row's panels, + PAD
    hspace = a row's x tick labels and x label + the next row's titles, + PAD
    right  = the figure's legend, or the colour bar (COLORBAR_PX, its tick labels and label), + PAD
"""

from __future__ import annotations

from typing import Any

PAD_PX = 6.0  # between the pieces, and at the figure's edges
COLORBAR_PX = 20.0  # the colour bar's width
COLORBAR = "<colorbar>"  # the label of a colour bar's axes (as matplotlib's own)


def _text_px(fig, renderer, text: str, size: Any, rotation: float = 0.0) -> tuple[float, float]:
    """(width, height) [px] of ``text`` at font ``size``."""
    from matplotlib.text import Text

    if not text:
        return 0.0, 0.0
    t = Text(0, 0, text, fontsize=size, rotation=rotation)
    t.set_figure(fig)
    box = t.get_window_extent(renderer)
    return box.width, box.height


def _tick_labels(axis) -> list[str]:
    """The labels the axis will draw: its locators' ticks within the view, through its formatters."""
    lo, hi = sorted(axis.get_view_interval())
    eps = 1e-9 * max(abs(lo), abs(hi), 1e-300)
    out: list[str] = []
    for part in (axis.major, axis.minor):
        locs = list(part.locator())
        labels = part.formatter.format_ticks(locs)
        out += [s for v, s in zip(locs, labels, strict=True) if lo - eps <= v <= hi + eps and s]
    return out


def _ticks_px(fig, renderer, axis, side: str) -> float:
    """The room [px] across the axis for its tick marks and labels on ``side`` (``left``, ``bottom``, ``right``)."""
    import matplotlib as mpl

    rc: Any = mpl.rcParams  # typed for its literal keys only
    name = "ytick" if side in ("left", "right") else "xtick"
    params = axis.get_tick_params()
    marks = rc[f"{name}.major.size"] + rc[f"{name}.major.pad"]
    room = marks * fig.dpi / 72 if params.get(side, True) else 0.0
    if not params.get(f"label{side}", side in ("left", "bottom")):
        return room
    size = params.get("labelsize", rc[f"{name}.labelsize"])
    rotation = params.get("rotation", 0.0)
    sizes = [_text_px(fig, renderer, s, size, rotation) for s in _tick_labels(axis)]
    across = [w if side in ("left", "right") else h for w, h in sizes]
    return room + max(across, default=0.0)


def _label_px(fig, renderer, label, pad_pt: float) -> float:
    """The room [px] across its axis for an axis label or a title, with its pad [pt]."""
    text = label.get_text()
    if not text:
        return 0.0
    w, h = _text_px(fig, renderer, text, label.get_fontsize(), label.get_rotation())
    return (w if label.get_rotation() else h) + pad_pt * fig.dpi / 72


def _axis_px(fig, renderer, axis, side: str) -> float:
    """Tick marks, tick labels and axis label of ``axis`` on ``side`` [px]."""
    return _ticks_px(fig, renderer, axis, side) + _label_px(fig, renderer, axis.label, axis.labelpad)


def _cells(fig) -> list[tuple[Any, int, int, int]]:
    """(axes, first row, last row, column) of each visible panel on the figure's grid."""
    out = []
    for ax in fig.axes:
        spec = ax.get_subplotspec()
        if spec is None or not ax.get_visible():
            continue
        rows, cols = spec.rowspan, spec.colspan
        out.append((ax, rows.start, rows.stop - 1, cols.start))
    return out


def apply(fig) -> None:
    """Place the panels of ``fig`` (a grid from ``plt.subplots``), its colour bar and legend."""
    import matplotlib as mpl

    renderer = fig.canvas.get_renderer()
    w_px, h_px = fig.bbox.width, fig.bbox.height
    cells = _cells(fig)
    if not cells:
        return
    n_rows, n_cols = cells[0][0].get_subplotspec().get_gridspec().get_geometry()
    left = [0.0] * n_cols
    below = [0.0] * n_rows
    above = [0.0] * n_rows
    for ax, first, last, col in cells:
        left[col] = max(left[col], _axis_px(fig, renderer, ax.yaxis, "left"))
        below[last] = max(below[last], _axis_px(fig, renderer, ax.xaxis, "bottom"))
        title = _label_px(fig, renderer, ax.title, mpl.rcParams["axes.titlepad"])
        above[first] = max(above[first], title + _offset_px(fig, renderer, ax))
    right = PAD_PX
    if (cbar := next((ax for ax in fig.axes if ax.get_label() == COLORBAR), None)) is not None:
        right += 2 * PAD_PX + COLORBAR_PX + _axis_px(fig, renderer, cbar.yaxis, "right")
    for legend in fig.legends:
        right = max(right, legend.get_window_extent(renderer).width + 2 * PAD_PX)
    out = _texts_out(fig, renderer, cells, (left, below, above, right), w_px, h_px)  # where they land
    if any(v > 0 for v in out):  # annotations beyond their panel: room for them too (a second pass)
        out_l, out_b, out_t, out_r = out
        left[0] += out_l
        below[-1] += out_b
        above[0] += out_t
        right += out_r
    _place(fig, cells, (left, below, above, right), w_px, h_px)
    for ax, *_ in cells:
        _pin_title(fig, ax)


def _pin_title(fig, ax) -> None:
    """Keep the panel's title where it is, at the panel's top, when matplotlib would not move it.

    At each draw matplotlib lifts a title above what sits on the panel's top (x tick labels there,
    the y axis' offset text under the title), and finds out by laying out every y tick again: a fifth
    of metrics.png's cost. With x ticks and their labels at the bottom only, no twin, inset or aligned
    title and no offset text, nothing is there: the title stays at y = 1 (its pad above the top), so
    it is pinned there, where matplotlib would leave it.
    """
    titles = (ax.title, ax._left_title, ax._right_title)
    if not ax.get_title() or getattr(ax, "_autotitlepos", None) is False:  # untitled, or pinned already
        return
    x = ax.xaxis
    on_top = any(
        t.label2.get_visible() or t.tick2line.get_visible() for t in (*x.majorTicks[:1], *x.minorTicks[:1])
    )
    alone = not ax.child_axes and ax._twinned_axes.get_siblings(ax) == [ax]
    aligned = fig._align_label_groups.get("title")  # matplotlib ≥ 3.9 aligns titles too
    alone = alone and (aligned is None or aligned.get_siblings(ax) == [ax])
    offset = ax.yaxis.offsetText.get_visible() and ax.yaxis.get_major_formatter().get_offset()
    if (
        on_top
        or not alone
        or offset
        or x.get_label_position() != "bottom"
        or any(t.get_position()[1] != 1.0 for t in titles)
    ):
        return
    ax._autotitlepos = False  # matplotlib's own switch, as set_title(..., y=…) sets it


def _place(fig, cells, room, w_px: float, h_px: float) -> None:
    left, below, above, right = room
    n_rows, n_cols = cells[0][0].get_subplotspec().get_gridspec().get_geometry()
    l_px, r_px = left[0] + PAD_PX, right
    t_px, b_px = above[0] + PAD_PX, below[-1] + PAD_PX
    ws_px = max(left[1:], default=0.0) + PAD_PX
    hs_px = max((below[r] + above[r + 1] for r in range(n_rows - 1)), default=0.0) + PAD_PX
    ax_w = (w_px - l_px - r_px - (n_cols - 1) * ws_px) / n_cols
    ax_h = (h_px - t_px - b_px - (n_rows - 1) * hs_px) / n_rows
    fig.subplots_adjust(
        left=l_px / w_px, right=1 - r_px / w_px, bottom=b_px / h_px, top=1 - t_px / h_px,
        wspace=ws_px / ax_w, hspace=hs_px / ax_h,
    )  # fmt: skip
    cbar = next((ax for ax in fig.axes if ax.get_label() == COLORBAR), None)
    if cbar is not None:
        x0 = 1 - (r_px - 2 * PAD_PX) / w_px
        cbar.set_position([x0, b_px / h_px, COLORBAR_PX / w_px, 1 - (t_px + b_px) / h_px])


def _texts_out(fig, renderer, cells, room, w_px: float, h_px: float) -> tuple[float, ...]:
    """How far [px] the panels' annotations reach past the outer panels' edges (left, bottom, top,
    right), once the panels are placed: the λ labels of tradeoff.png, the names of the events."""
    _place(fig, cells, room, w_px, h_px)
    n_rows, n_cols = cells[0][0].get_subplotspec().get_gridspec().get_geometry()
    out = [0.0, 0.0, 0.0, 0.0]
    for ax, first, last, col in cells:
        texts = [t for t in ax.texts if t.get_visible() and t.get_in_layout() and t.get_text()]
        if not texts:
            continue
        box = ax.get_window_extent(renderer)
        for t in texts:
            b = t.get_window_extent(renderer)
            if col == 0:
                out[0] = max(out[0], box.x0 - b.x0)
            if last == n_rows - 1:
                out[1] = max(out[1], box.y0 - b.y0)
            if first == 0:
                out[2] = max(out[2], b.y1 - box.y1)
            if col == n_cols - 1:
                out[3] = max(out[3], b.x1 - box.x1)
    return tuple(out)


def _offset_px(fig, renderer, ax) -> float:
    """The y axis' offset or multiplier text above the panel (``1e-5``), if any."""
    text = ax.yaxis.get_major_formatter().get_offset()
    return _text_px(fig, renderer, text, ax.yaxis.offsetText.get_fontsize())[1] if text else 0.0
