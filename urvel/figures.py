"""The report's figures, drawn with matplotlib (Agg, no display) from each run's series.npz and summary.

One line per variant, coloured in the order of the swept value. Every figure has a fixed size in
pixels (``SIZES``), so a report is the same however it is built.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from urvel.report import RunData, Study

DPI = 100
SIZES = {  # file -> (width, height) [px]
    "errors.png": (1100, 700),
    "joint_speed.png": (1100, 700),
    "manipulability.png": (1100, 700),
    "sigma_min.png": (1100, 450),
    "damping.png": (1100, 450),
    "metrics.png": (1400, 700),
}
MAX_LEGEND = 12  # more variants than this on one numeric axis get a colour bar instead of a legend


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"font.size": 9, "axes.grid": True, "grid.alpha": 0.3, "axes.titlesize": 10})
    return plt


def _colors(n: int) -> list:
    plt = _plt()
    if n <= 10:
        return [plt.get_cmap("tab10")(i) for i in range(n)]
    return [plt.get_cmap("viridis")(0.92 * i / max(n - 1, 1)) for i in range(n)]


def _numeric_axis(study: Study) -> np.ndarray | None:
    """The swept values as numbers, if the sweep has one numeric axis."""
    if len(study.axes) != 1:
        return None
    try:
        return np.array([float(r.axes[study.axes[0]]) for r in study.runs])
    except ValueError:
        return None


def _label(study: Study, run: RunData) -> str:
    """A legend entry: ``λ=0.05`` for one axis; the bare values for a grid (the legend's title names the axes)."""
    from urvel.report import _short

    if len(study.axes) > 1:
        return ", ".join(run.axes[a] for a in study.axes)
    return _short(study, run)


def _figure(name: str, rows: int, cols: int = 1, sharex: bool = True):
    plt = _plt()
    w, h = SIZES[name]
    fig, axes = plt.subplots(
        rows, cols, figsize=(w / DPI, h / DPI), dpi=DPI, sharex=sharex, squeeze=False, layout="constrained"
    )
    return fig, axes.ravel()


def _events(ax, run: RunData, top: bool) -> None:
    """Dotted lines where a target switches on (named on the top panel); grey bands while reset is on."""
    for k, seg in enumerate(run.segments):
        if k > 0:
            ax.axvline(seg["start_s"], color="0.45", lw=0.8, ls=":")
        if top:
            ax.annotate(
                seg["target"],
                (seg["start_s"], 1.0),
                xycoords=("data", "axes fraction"),
                xytext=(3, -3),
                textcoords="offset points",
                va="top",
                fontsize=8,
                color="0.3",
            )
    s = run.series
    if s is not None and s["reset"].any():
        t, on = s["t_s"], s["reset"]
        edges = np.flatnonzero(np.diff(np.r_[0, on.astype(int), 0]))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            ax.axvspan(t[a], t[min(b, len(t) - 1)], color="0.85", lw=0, zorder=0)


def _legend(fig, axes, study: Study, lines: list) -> None:
    x = _numeric_axis(study)
    if x is not None and len(study.runs) > MAX_LEGEND:
        import matplotlib as mpl

        from urvel.report import axis_title

        n = len(study.runs)
        cmap = mpl.colors.ListedColormap(_colors(n))
        norm = mpl.colors.BoundaryNorm(np.arange(n + 1) - 0.5, n)
        cb = fig.colorbar(mpl.cm.ScalarMappable(norm=norm, cmap=cmap), ax=list(axes), location="right")
        ticks = np.arange(0, n, max(1, n // 8))
        cb.set_ticks(ticks, labels=[study.runs[i].axes[study.axes[0]] for i in ticks])
        cb.set_label(axis_title(study.axes[0]))
        return
    if len(lines) > 1:
        from urvel.report import axis_title

        title = ", ".join(axis_title(a) for a in study.axes) if len(study.axes) > 1 else None
        fig.legend(
            lines, [line.get_label() for line in lines], loc="outside right upper", fontsize=8, title=title,
            title_fontsize=8,
        )  # fmt: skip


def _series_runs(study: Study) -> list[tuple[RunData, dict, tuple]]:
    colors = _colors(len(study.runs))
    return [(r, r.series, c) for r, c in zip(study.runs, colors, strict=True) if r.series is not None]


def _time_figure(study: Study, name: str, panels: list[tuple[str, str, bool | None]], out: Path, extra=None):
    """Panels of (series key, y label, log) against time, one line per variant."""
    fig, axes = _figure(name, len(panels))
    lines = []
    runs = _series_runs(study)
    for i, (ax, (key, ylabel, log)) in enumerate(zip(axes, panels, strict=True)):
        if log is None:  # auto: log scale when the curves span more than a factor of 20
            ys = np.concatenate([s[key] for _, s, _ in runs])
            log = bool((ys > 0).all() and ys.max() / ys.min() > 20)
        for run, s, color in runs:
            y = s[key]
            if log:
                y = np.where(y > 0, y, np.nan)
            (line,) = ax.plot(s["t_s"], y, color=color, lw=1.0, label=_label(study, run))
            if i == 0:
                lines.append(line)
        if log:
            ax.set_yscale("log")
        ax.set_ylabel(ylabel)
        _events(ax, study.runs[0], top=i == 0)
        if extra is not None:
            extra(ax, key)
    axes[-1].set_xlabel("t [s]")
    axes[-1].set_xlim(0, max(float(s["t_s"][-1]) for _, s, _ in runs) if runs else 1)
    _legend(fig, axes, study, lines)
    return _save(fig, out / name)


def _save(fig, path: Path) -> Path:
    import io

    from PIL import Image  # a matplotlib dependency

    from urvel.recorders.base import commit, temp_path

    plt = _plt()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, metadata={"Software": None})
    plt.close(fig)
    buf.seek(0)
    # A 256-colour palette makes the PNG about 3× smaller and looks the same for line plots.
    image = Image.open(buf).convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT)
    tmp = temp_path(path)
    image.save(tmp, format="PNG", optimize=True)
    commit(tmp, path)
    return path


def _tolerance_lines(study: Study):
    s = next((r.series for r in study.runs if r.series is not None), None)

    def draw(ax, key):
        if s is None:
            return
        tol = {"position_error_m": s["tolerance_m"], "orientation_error_rad": s["tolerance_rad"]}.get(key)
        if tol is not None:
            ax.axhline(float(tol), color="k", lw=0.8, ls="--")
            ax.annotate("tolerance", (1.0, float(tol)), xycoords=("axes fraction", "data"), xytext=(-3, 2),
                        textcoords="offset points", ha="right", fontsize=8)  # fmt: skip

    return draw


def _limit_line(study: Study):
    s = next((r.series for r in study.runs if r.series is not None), None)

    def draw(ax, key):
        if s is None:
            return
        v = s["v_max_rad_s"]
        ax.axhline(float(v.max()), color="k", lw=0.8, ls="--")
        text = f"limit {v.max():g} rad/s" if np.ptp(v) == 0 else f"largest limit {v.max():g} rad/s"
        ax.annotate(text, (1.0, float(v.max())), xycoords=("axes fraction", "data"), xytext=(-3, 2),
                    textcoords="offset points", ha="right", fontsize=8)  # fmt: skip

    return draw


def _metric_figure(study: Study, out: Path) -> Path:
    """Each final metric against the swept value."""
    from urvel.report import axis_title, segment_columns

    fig, axes = _figure("metrics.png", 2, 4, sharex=False)
    x_num = _numeric_axis(study)
    n = len(study.runs)
    x = x_num if x_num is not None else np.arange(n, dtype=float)
    s = [r.summary for r in study.runs]
    v_max = next((float(r.series["v_max_rad_s"].max()) for r in study.runs if r.series is not None), None)

    def get(key):
        return np.array([np.nan if d.get(key) is None else float(d[key]) for d in s])

    panels = [
        ("final_position_error_m", "final ‖e_pos‖ [m]"),
        ("final_orientation_error_rad", "final θ [rad]"),
        ("max_joint_speed_rad_s", "peak max|qd_i| [rad/s]"),
        ("saturated_fraction", "saturated fraction"),
        ("min_manipulability", "min w = √det(J Jᵀ)"),
        ("min_sigma", "min σ_min"),
        ("pinv_fallbacks", "pinv fallbacks [steps]"),
    ]
    for ax, (key, title) in zip(axes, panels, strict=False):
        y = get(key)
        ax.plot(x, y, "o-", color="C0", ms=4)
        ax.set_title(title)
        finite = y[np.isfinite(y)]
        if finite.size and (finite > 0).all() and finite.max() / finite.min() > 20:
            ax.set_yscale("log")
        if key == "max_joint_speed_rad_s" and v_max is not None:
            ax.axhline(v_max, color="k", lw=0.8, ls="--")
    ax = axes[7]
    for j, (k, target) in enumerate(segment_columns(study)):
        y = []
        for run in study.runs:
            segs = run.segments
            t = (
                segs[k - 1].get("time_to_reach_s")
                if len(segs) >= k and segs[k - 1]["target"] == target
                else None
            )
            y.append(np.nan if t is None else t)
        ax.plot(x, y, "o-", ms=4, color=f"C{j % 10}", label=f"{k}. {target}")
    ax.set_title("time to reach [s] (gap: not reached)")
    if segment_columns(study):
        ax.legend(fontsize=7)
    axis_name = " × ".join(axis_title(a) for a in study.axes)
    for ax in axes:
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
        ax.set_xlabel(axis_name)
    return _save(fig, out / "metrics.png")


def make_figures(study: Study, out: Path) -> list[tuple[str, str, str]]:
    """Draw every figure into ``out``; returns (file, caption, one-line description) for report.md."""
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("*.png"):  # the figures folder is the report's own: drop figures of an earlier build
        old.unlink()
    made: list[tuple[str, str, str]] = []
    if not _series_runs(study):
        return made
    _time_figure(
        study,
        "errors.png",
        [("position_error_m", "‖e_pos‖ [m]", True), ("orientation_error_rad", "θ = ‖e_ori‖ [rad]", True)],
        out,
        _tolerance_lines(study),
    )
    made.append(("errors.png", "Position and orientation error",
                 "‖t_d − t‖ and the rotation angle θ against time (log scale; dashed: the tolerance). "
                 "Dotted lines: a new target; grey: reset."))  # fmt: skip
    _time_figure(
        study,
        "joint_speed.png",
        [
            ("max_abs_qd_rad_s", "max_i |qd_i| [rad/s]", False),
            ("max_abs_u_rad_s", "max_i |u_i| [rad/s]", True),
        ],
        out,
        _limit_line(study),
    )
    made.append(("joint_speed.png", "Joint speed",
                 "Top: the largest joint speed after the velocity limit (dashed). Bottom: the largest "
                 "command before the limit, log scale."))  # fmt: skip
    _time_figure(
        study,
        "manipulability.png",
        [("w_position", "w_position = √det(J_p J_pᵀ)", None), ("w_orientation", "w_orientation = √det(J_o J_oᵀ)", None)],
        out,
    )  # fmt: skip
    made.append(("manipulability.png", "Manipulability",
                 "The exercise's two gauges: translational and rotational manipulability against time "
                 "(per point: the minimum over its samples)."))  # fmt: skip
    _time_figure(study, "sigma_min.png", [("sigma_min", "σ_min of J", True)], out)
    made.append(("sigma_min.png", "Smallest singular value",
                 "σ_min of J against time (log scale): how close the arm comes to a singular configuration."))  # fmt: skip
    if any(np.ptp(s["lam"]) > 0 for _, s, _ in _series_runs(study)):
        _time_figure(study, "damping.png", [("lam", "λ_k", False)], out)
        made.append(("damping.png", "Damping", "λ_k against time (per point: the largest over its samples)."))
    if study.is_sweep:
        _metric_figure(study, out)
        made.append(("metrics.png", "Metrics against the swept value",
                     "Each summary metric of each variant against its swept value."))  # fmt: skip
    return made
