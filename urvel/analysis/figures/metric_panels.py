"""metrics.png: each plotted summary metric against the swept value, a line per segment (its own value,
summary.json's segments; a reset phase dashed), and the times to reach each target. The panels are
``metrics.plotted()``, in column order, then the times; the legend names the segments."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from urvel.analysis import metrics
from urvel.analysis.figures.base import fig_legend, figure, numeric_axis, save
from urvel.analysis.labels import axis_title
from urvel.analysis.study import reach_times, segment_columns, segments_by_column

if TYPE_CHECKING:
    from urvel.analysis.study import Study

ROWS = 2
MAX_LABELS = 8  # labelled swept values per panel


def _values(study: Study, key: str) -> np.ndarray:
    return np.array([np.nan if r.summary.get(key) is None else float(r.summary[key]) for r in study.runs])


def _reach_panel(ax, study: Study, x: np.ndarray) -> None:
    """Time to reach [s] of each target segment against the swept value; a gap where it was not reached.
    Each segment has its colour of the other panels (the figure's legend)."""
    every = segment_columns(study, resets=True)
    for k, target in segment_columns(study):
        t = [reach_times(run).get((k, target)) for run in study.runs]
        color = f"C{every.index((k, target)) % 10}"
        ax.plot(x, [np.nan if v is None else v for v in t], "o-", ms=4, color=color, label=f"{k}. {target}")
    ax.set_title("time to reach [s] (gap: not reached)")


def _swept_axis(axes: list, study: Study, x_num: np.ndarray | None, x: np.ndarray) -> None:
    """The panels' shared x axis: the swept values (log or symlog when they span a wide range), or the
    variants' labels. A grid line at every value; a label at every k-th (at most MAX_LABELS: more would
    overlap), on the lowest panel of each column only (text layout is most of a figure's cost)."""
    from matplotlib import rcParams
    from matplotlib.collections import LineCollection

    step = math.ceil(len(x) / MAX_LABELS)
    first = axes[0]  # the panels share x: its scale, limits and ticks are every panel's
    if x_num is not None:
        positive = x_num[x_num > 0]
        if (x_num == 0).any() and positive.size:
            first.set_xscale("symlog", linthresh=float(positive.min()), linscale=0.5)
        elif positive.size == x_num.size and x_num.max() / x_num.min() > 20:
            first.set_xscale("log")
        ticks, labels = x_num, [r.axes[study.axes[0]] for r in study.runs]
        style: dict = {}
        rotation = 45 if len(labels) > 6 else 0
        # the same 4 % margin on every panel, measured in the scale's own coordinates
        tr = first.xaxis.get_transform()
        lo, hi = tr.transform([x_num.min(), x_num.max()])
        pad = 0.04 * (hi - lo) if hi > lo else 1.0
        first.set_xlim(*tr.inverted().transform([lo - pad, hi + pad]))
    else:
        ticks, labels = x, [", ".join(r.axes[a] for a in study.axes) for r in study.runs]
        style, rotation = {"ha": "right"}, 30
    title = " × ".join(axis_title(a) for a in study.axes)
    cols = math.ceil(len(axes) / ROWS) if len(axes) > 1 else 1
    for i, ax in enumerate(axes):
        lowest = i + cols >= len(axes)  # nothing visible below it
        if lowest:
            ax.set_xticks(ticks[::step], labels[::step], **style)
        ax.tick_params(axis="x", which="both", labelbottom=lowest, labelrotation=rotation, labelsize=7)
        ax.minorticks_off()
        ax.xaxis.grid(False)
        grid = LineCollection([[(v, 0), (v, 1)] for v in ticks], transform=ax.get_xaxis_transform(),
                              colors=rcParams["grid.color"], linewidths=rcParams["grid.linewidth"],
                              alpha=rcParams["grid.alpha"], zorder=1.5)  # fmt: skip
        ax.add_collection(grid, autolim=False)
        if lowest:
            ax.set_xlabel(title)


def _segment_lines(ax, study: Study, key: str, cols: list[tuple[int, str]]) -> list:
    """One line per segment: its own value of ``key`` against the swept value (reset phases dashed)."""
    lines = []
    for j, c in enumerate(cols):
        segs = [segments_by_column(r).get(c) for r in study.runs]
        y = np.array([np.nan if s is None or s.get(key) is None else float(s[key]) for s in segs])
        reset = c[1] == "reset"
        (line,) = ax.plot(
            x_of(study), y, "s--" if reset else "o-", ms=3.5, lw=1.0 if reset else 1.4,
            color=f"C{j % 10}", label=f"{c[0]}. {c[1]}", zorder=3 if reset else 2,
        )  # fmt: skip
        lines.append(line)
    return lines


def x_of(study: Study) -> np.ndarray:
    """The x positions: the swept values, or the variants' places in order."""
    x_num = numeric_axis(study)
    return x_num if x_num is not None else np.arange(len(study.runs), dtype=float)


def _log_if_wide(ax) -> None:
    """A log y axis when the panel's positive values span more than a factor of 20."""
    ys = np.concatenate([line.get_ydata() for line in ax.get_lines()] or [np.empty(0)])
    finite = ys[np.isfinite(ys)]
    if finite.size and (finite > 0).all() and finite.max() / finite.min() > 20:
        ax.set_yscale("log")


def metric_figure(study: Study, out: Path) -> Path:
    """Draw metrics.png into ``out``: a panel per plotted metric, each segment's own value a line (the
    whole run's is the largest or smallest of them: report.md's results), then the times to reach."""
    shown = metrics.plotted()
    fig, axes = figure("metrics.png", ROWS, math.ceil((len(shown) + 1) / ROWS))
    x_num = numeric_axis(study)
    x = x_of(study)
    v_max = next((float(r.series["v_max_rad_s"].max()) for r in study.runs if r.series is not None), None)
    cols = segment_columns(study, resets=True)
    lines: list = []
    for ax, m in zip(axes, shown, strict=False):
        if any(m.key in s for r in study.runs for s in r.segments):
            lines = _segment_lines(ax, study, m.key, cols)
        else:  # summaries of an older urvel (segments without metrics): the whole run's value
            ax.plot(x, _values(study, m.key), "o-", color="C0", ms=4)
        ax.set_title(m.plot)
        _log_if_wide(ax)
        if m.key in ("max_joint_speed_rad_s", "max_command_rad_s") and v_max is not None:  # the limit
            ax.axhline(v_max, color="k", lw=0.8, ls="--")
    _reach_panel(axes[len(shown)], study, x)
    for ax in axes[len(shown) + 1 :]:
        ax.set_visible(False)
    _swept_axis(list(axes[: len(shown) + 1]), study, x_num, x)
    if lines:
        fig_legend(fig, lines, "segment")
    elif axes[len(shown)].get_lines():  # no segment lines: the times' own legend names the targets
        axes[len(shown)].legend(fontsize=7)
    return save(fig, out / "metrics.png")
