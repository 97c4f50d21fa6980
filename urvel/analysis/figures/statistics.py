"""The figures of a Monte-Carlo sweep: its samples' statistics per group of the other axes.

success.png: the share of samples that reached each target, with its 95 % Wilson interval;
reach_times.png: the distribution of the times to reach each target; distributions.png: that of peak
joint speed and the other plotted metrics. Along x: the values of the last other axis (λ, typically);
one colour for each value of the axes before it (``around=singular_1`` …). A box spans the 25th–75th
percentiles, its whiskers the 10th–90th, the line in it is the median.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from urvel.analysis import metrics
from urvel.analysis.figures.base import colors, fig_legend, figure, save
from urvel.analysis.labels import axis_title
from urvel.analysis.stats import Group, groups, wilson
from urvel.analysis.study import segment_columns
from urvel.sweeps.axes import SAMPLE

if TYPE_CHECKING:
    from urvel.analysis.study import Study

WIDTH = 0.7  # of one x slot, shared by the series' boxes


class Layout:
    """Where each group goes: x slot (a value of the last other axis) and series (the other values)."""

    def __init__(self, study: Study):
        others = [a for a in study.axes if a != SAMPLE]
        self.x_axis = others[-1] if others else None
        self.groups = groups(study)
        self.x = list(dict.fromkeys(self._x(g) for g in self.groups))
        self.series = list(dict.fromkeys(self._s(g) for g in self.groups))
        self.colors = colors(len(self.series))

    def _x(self, g: Group) -> str:
        return g.values[self.x_axis] if self.x_axis else "all samples"

    def _s(self, g: Group) -> str:
        return ", ".join(f"{axis_title(a)}={v}" for a, v in g.values.items() if a != self.x_axis)

    def place(self, g: Group) -> tuple[float, int]:
        """(x position, series index) of a group; the series sit side by side within an x slot."""
        s = self.series.index(self._s(g))
        n = len(self.series)
        return self.x.index(self._x(g)) + (s - (n - 1) / 2) * WIDTH / n, s

    def finish(self, ax, title: str) -> None:
        ax.set_title(title)
        ax.set_xticks(range(len(self.x)))
        ax.set_xticklabels(self.x)
        ax.tick_params(axis="x", labelrotation=45 if len(self.x) > 8 else 0, labelsize=7)
        ax.set_xlim(-0.5, len(self.x) - 0.5)
        ax.set_xlabel(axis_title(self.x_axis) if self.x_axis else "")

    def legend(self, fig, ax) -> None:
        if len(self.series) > 1:
            handles = [
                ax.plot([], [], "s", color=c, label=s)[0]
                for s, c in zip(self.series, self.colors, strict=True)
            ]
            fig_legend(fig, handles)


def _boxes(ax, layout: Layout, values: list[tuple[Group, np.ndarray]], log: bool) -> None:
    """A box per group: 25th–75th percentiles, whiskers 10th–90th, the median; nothing for no values."""
    n = len(layout.series)
    for g, v in values:
        v = v[np.isfinite(v) & (v > 0)] if log else v[np.isfinite(v)]
        if not v.size:
            continue
        x, s = layout.place(g)
        ax.bxp(
            [{"med": np.percentile(v, 50), "q1": np.percentile(v, 25), "q3": np.percentile(v, 75),
              "whislo": np.percentile(v, 10), "whishi": np.percentile(v, 90), "fliers": []}],
            positions=[x], widths=0.8 * WIDTH / n, patch_artist=True, manage_ticks=False,
            boxprops={"facecolor": layout.colors[s], "alpha": 0.6}, medianprops={"color": "k"},
        )  # fmt: skip
    if log:
        ax.set_yscale("log")


def _wide(values: list[np.ndarray]) -> bool:
    x = np.concatenate(values) if values else np.array([])
    x = x[np.isfinite(x)]
    return bool(x.size and (x > 0).all() and x.max() / x.min() > 20)


def success_figure(study: Study, out: Path) -> Path:
    """success.png: per target, the share of samples that reached it, with its 95 % Wilson interval."""
    layout, segs = Layout(study), segment_columns(study)
    fig, axes = figure("success.png", 1, max(1, len(segs)), sharex=False)
    for ax, seg in zip(axes, segs, strict=False):
        for s, name in enumerate(layout.series):
            pts = [
                (layout.place(g)[0], g.reached(seg), len(g.runs))
                for g in layout.groups
                if layout._s(g) == name
            ]
            x = np.array([p[0] for p in pts])
            share = np.array([k / n for _, k, n in pts])
            lo, hi = np.array([wilson(k, n) for _, k, n in pts]).T
            ax.errorbar(x, 100 * share, yerr=100 * np.maximum(0, [share - lo, hi - share]), fmt="o-", ms=4,
                        color=layout.colors[s], capsize=3, label=name)  # fmt: skip
        ax.set_ylim(-3, 103)
        ax.set_ylabel("reached [% of samples]")
        layout.finish(ax, f"{seg[0]}. {seg[1]} reached (bars: 95 % interval)")
    layout.legend(fig, axes[0])
    return save(fig, out / "success.png")


def reach_figure(study: Study, out: Path) -> Path:
    """reach_times.png: per target, the times to reach it of the samples that did."""
    layout, segs = Layout(study), segment_columns(study)
    fig, axes = figure("reach_times.png", 1, max(1, len(segs)), sharex=False)
    for ax, seg in zip(axes, segs, strict=False):
        values = [(g, g.times(seg)) for g in layout.groups]
        _boxes(ax, layout, values, log=False)
        ax.set_ylabel("time to reach [s]")
        layout.finish(ax, f"{seg[0]}. {seg[1]}: time to reach (samples that reached it)")
    layout.legend(fig, axes[0])
    return save(fig, out / "reach_times.png")


def distributions_figure(study: Study, out: Path) -> Path:
    """distributions.png: a panel per plotted metric, a box per group."""
    layout, shown = Layout(study), metrics.plotted()
    rows = 2
    fig, axes = figure("distributions.png", rows, math.ceil(len(shown) / rows), sharex=False)
    for ax, m in zip(axes, shown, strict=False):
        values = [(g, g.metric(m.key)) for g in layout.groups]
        _boxes(ax, layout, values, log=_wide([v for _, v in values]))
        layout.finish(ax, str(m.plot))
    for ax in axes[len(shown) :]:
        ax.set_visible(False)
    layout.legend(fig, axes[0])
    return save(fig, out / "distributions.png")


def statistics_figures(study: Study, out: Path) -> list[tuple[str, str, str]]:
    """Draw the three figures; (file, caption, one-line description) for report.md."""
    success_figure(study, out)
    reach_figure(study, out)
    distributions_figure(study, out)
    box = "Boxes: 25th–75th percentile, whiskers: 10th–90th, line: median."
    return [
        ("success.png", "Share of samples that reached each target",
         "Per target and group, with the 95 % Wilson interval of the share."),
        ("reach_times.png", "Time to reach each target", f"Over the samples that reached it. {box}"),
        ("distributions.png", "Peak joint speed and the other metrics",
         f"Each plotted summary metric over the group's samples. {box}"),
    ]  # fmt: skip
