"""metrics.png: each plotted summary metric of each variant against its swept value, and the times to
reach each target. The panels are ``metrics.plotted()``, in column order, then the times."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from urvel.analysis import metrics
from urvel.analysis.figures.base import figure, numeric_axis, save
from urvel.analysis.labels import axis_title
from urvel.analysis.study import reach_times, segment_columns

if TYPE_CHECKING:
    from urvel.analysis.study import Study

ROWS = 2


def _values(study: Study, key: str) -> np.ndarray:
    return np.array([np.nan if r.summary.get(key) is None else float(r.summary[key]) for r in study.runs])


def _reach_panel(ax, study: Study, x: np.ndarray) -> None:
    """Time to reach [s] of each segment against the swept value; a gap where it was not reached."""
    cols = segment_columns(study)
    for j, (k, target) in enumerate(cols):
        t = [reach_times(run).get((k, target)) for run in study.runs]
        ax.plot(
            x, [np.nan if v is None else v for v in t], "o-", ms=4, color=f"C{j % 10}", label=f"{k}. {target}"
        )
    ax.set_title("time to reach [s] (gap: not reached)")
    if cols:
        ax.legend(fontsize=7)


def _swept_axis(ax, study: Study, x_num: np.ndarray | None, x: np.ndarray) -> None:
    """The x axis: the swept values (log or symlog when they span a wide range), or the variants' labels."""
    if x_num is not None:
        positive = x_num[x_num > 0]
        if (x_num == 0).any() and positive.size:
            ax.set_xscale("symlog", linthresh=float(positive.min()), linscale=0.5)
        elif positive.size == x_num.size and x_num.max() / x_num.min() > 20:
            ax.set_xscale("log")
        labels = [r.axes[study.axes[0]] for r in study.runs]
        ax.set_xticks(x_num)
        ax.set_xticklabels(labels, rotation=45 if len(labels) > 6 else 0, fontsize=7)
        if ax.get_xscale() != "linear":
            ax.minorticks_off()
        # the same 4 % margin on every panel, measured in the scale's own coordinates
        tr = ax.xaxis.get_transform()
        lo, hi = tr.transform([x_num.min(), x_num.max()])
        pad = 0.04 * (hi - lo) if hi > lo else 1.0
        ax.set_xlim(*tr.inverted().transform([lo - pad, hi + pad]))
    else:
        ax.set_xticks(x)
        values = [", ".join(r.axes[a] for a in study.axes) for r in study.runs]
        ax.set_xticklabels(values, rotation=30, ha="right", fontsize=7)
    ax.set_xlabel(" × ".join(axis_title(a) for a in study.axes))


def metric_figure(study: Study, out: Path) -> Path:
    """Draw metrics.png into ``out``: a panel per plotted metric, then the times to reach each target."""
    shown = metrics.plotted()
    fig, axes = figure("metrics.png", ROWS, math.ceil((len(shown) + 1) / ROWS), sharex=False)
    x_num = numeric_axis(study)
    x = x_num if x_num is not None else np.arange(len(study.runs), dtype=float)
    v_max = next((float(r.series["v_max_rad_s"].max()) for r in study.runs if r.series is not None), None)
    for ax, m in zip(axes, shown, strict=False):
        y = _values(study, m.key)
        ax.plot(x, y, "o-", color="C0", ms=4)
        ax.set_title(m.plot)
        finite = y[np.isfinite(y)]
        if finite.size and (finite > 0).all() and finite.max() / finite.min() > 20:
            ax.set_yscale("log")
        if m.key == "max_joint_speed_rad_s" and v_max is not None:  # the velocity limit it is held to
            ax.axhline(v_max, color="k", lw=0.8, ls="--")
    _reach_panel(axes[len(shown)], study, x)
    for ax in axes:
        _swept_axis(ax, study, x_num, x)
    return save(fig, out / "metrics.png")
