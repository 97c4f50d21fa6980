"""What every figure shares: matplotlib (Agg, no display), sizes in pixels, colours, legend, saving.

One line per variant, coloured in the order of the swept value. Every figure has a fixed size in
pixels (``SIZES``), so a report is the same however it is built.
"""

from __future__ import annotations

import functools
import threading
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from urvel.analysis.figures import layout
from urvel.analysis.figures.layout import COLORBAR
from urvel.analysis.figures.parallel import submit
from urvel.analysis.labels import axis_title, variant

if TYPE_CHECKING:
    from urvel.analysis.study import RunData, Study

DPI = 100
SIZES = {  # file -> (width, height) [px]
    "errors.png": (1100, 700),
    "joint_speed.png": (1100, 700),
    "manipulability.png": (1100, 700),
    "sigma_min.png": (1100, 450),
    "damping.png": (1100, 450),
    "metrics.png": (1400, 700),
    "success.png": (1100, 450),
    "reach_times.png": (1100, 450),
    "distributions.png": (1400, 700),
    "joints.png": (1400, 1100),
    "tradeoff.png": (900, 600),
}
MAX_LEGEND = 12  # more variants than this on one numeric axis get a colour bar instead of a legend


_warming: threading.Thread | None = None


def plt():
    """matplotlib.pyplot on the Agg backend, with the report's style (imported on first use: it is slow)."""
    if _warming is not None and _warming is not threading.current_thread():
        _warming.join()  # its imports first: then no figure is drawn while another thread starts up
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as pyplot
    from PIL import Image  # a matplotlib dependency

    import urvel.analysis.figures.ticks  # noqa: F401 - here, not in each figure's child process

    Image.preinit()  # PIL's image plugins (PNG among them) once, not in each child as it saves
    pyplot.rcParams.update({"font.size": 9, "axes.grid": True, "grid.alpha": 0.3, "axes.titlesize": 10})
    return pyplot


def warm_up() -> None:
    """Import matplotlib and draw a first, throw-away figure (fonts, mathtext) in a background thread.

    A sweep whose variants run on local Dask workers starts it before the simulation, so that this work
    (about a second) overlaps it instead of delaying the report; ``plt()`` waits for it. Not when they
    run in this process: the loop holds the GIL for most of each step, so the two would take turns,
    and a 32-variant `--jobs 1` sweep took longer with it (20.2 s against 19.2 s, median of 5). It draws
    nothing that is kept, so the figures are the same bytes with or without it. Not a daemon: a sweep
    that ends early (bad law, interrupted) waits for it at exit, as a daemon thread still inside
    matplotlib's C code when the interpreter shuts down can abort the process."""
    global _warming
    if _warming is None:
        _warming = threading.Thread(target=_first_figure, name="urvel-figures-warm-up")
        _warming.start()


def _first_figure() -> None:
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        plt()
        fig = Figure(figsize=(2, 2), dpi=DPI)
        FigureCanvasAgg(fig)
        ax = fig.subplots()
        ax.semilogy([0.0, 1.0], [1e-3, 1.0])  # the log axis' mathtext labels
        ax.set_title("‖e‖ θ λ σ_min")
        fig.canvas.draw()
    except BaseException:  # noqa: BLE001, S110 - only a head start: the report's own plt() reports any error
        pass


def colors(n: int) -> list:
    """n colours: tab10 for up to 10 variants, else evenly along viridis."""
    p = plt()  # one look-up of the colour map for all n (each get_cmap is a fresh copy, built on first use)
    if n <= 10:
        return [tuple(c) for c in p.get_cmap("tab10")(np.arange(n)).tolist()]
    return [tuple(c) for c in p.get_cmap("viridis")(0.92 * np.arange(n) / max(n - 1, 1)).tolist()]


def numeric_axis(study: Study) -> np.ndarray | None:
    """The swept values as numbers, if the sweep has one numeric axis."""
    if len(study.axes) != 1:
        return None
    try:
        return np.array([float(r.axes[study.axes[0]]) for r in study.runs])
    except ValueError:
        return None


def label(study: Study, run: RunData) -> str:
    """A legend entry: ``λ=0.05`` for one axis; the bare values for a grid (the legend's title names the axes)."""
    if len(study.axes) > 1:
        return ", ".join(run.axes[a] for a in study.axes)
    return variant(study, run)


def figure(name: str, rows: int, cols: int = 1, sharex: bool = True):
    """A figure of ``SIZES[name]`` pixels and its axes, flattened."""
    w, h = SIZES[name]
    fig, axes = plt().subplots(rows, cols, figsize=(w / DPI, h / DPI), dpi=DPI, sharex=sharex, squeeze=False)
    return fig, axes.ravel()


def series_runs(study: Study) -> list[tuple[RunData, dict, tuple]]:
    """(run, its series, its colour) for every run that has a series.npz."""
    cs = colors(len(study.runs))
    return [(r, r.series, c) for r, c in zip(study.runs, cs, strict=True) if r.series is not None]


def legend(fig, axes, study: Study, lines: list) -> None:
    """A legend of the variants; a colour bar instead for many variants along one numeric axis."""
    x = numeric_axis(study)
    if x is not None and len(study.runs) > MAX_LEGEND:
        import matplotlib as mpl

        n = len(study.runs)
        cmap = mpl.colors.ListedColormap(colors(n))
        norm = mpl.colors.BoundaryNorm(np.arange(n + 1) - 0.5, n)
        cax = fig.add_axes((0.0, 0.0, 1.0, 1.0), label=COLORBAR)  # placed by urvel.analysis.figures.layout
        cb = fig.colorbar(mpl.cm.ScalarMappable(norm=norm, cmap=cmap), cax=cax)
        ticks = np.arange(0, n, max(1, n // 8))
        cb.set_ticks(ticks, labels=[study.runs[i].axes[study.axes[0]] for i in ticks])
        cb.set_label(axis_title(study.axes[0]))
        return
    if len(lines) > 1:
        title = ", ".join(axis_title(a) for a in study.axes) if len(study.axes) > 1 else None
        fig_legend(fig, lines, title)


def fig_legend(fig, handles: list, title: str | None = None) -> None:
    """The figure's legend, at its top right (urvel.analysis.figures.layout keeps the panels clear of it)."""
    fig.legend(handles, [h.get_label() for h in handles], loc="upper right", fontsize=8, title=title,
               title_fontsize=8)  # fmt: skip


def save(fig, path: Path) -> Path:
    """Write the figure as a palette PNG (temp name, then renamed); the same figure gives the same bytes.

    Inside make_figures it is rendered in a child process (urvel.analysis.figures.parallel); the file
    is complete once make_figures returns."""
    from urvel.analysis.figures.ticks import lean_log_axes

    lean_log_axes(fig)
    submit(functools.partial(_write_png, fig, path), path)
    plt().close(fig)
    return path


def _write_png(fig, path: Path) -> None:
    from PIL import Image  # a matplotlib dependency

    from urvel.atomic import commit, temp_path

    # savefig would encode a PNG only for it to be decoded again: lay out, draw once, take the pixels.
    layout.apply(fig)
    fig.canvas.draw()
    rgba = fig.canvas.buffer_rgba()
    w, h = fig.canvas.get_width_height(physical=True)
    rgb = Image.frombuffer("RGBA", (w, h), rgba, "raw", "RGBA", 0, 1).convert("RGB")  # in C: ~6× numpy's copy
    # A 256-colour palette makes the PNG about 3× smaller and looks the same for line plots (mean error
    # about 1/255). The octree is ~6× faster than median cut and zlib's level 6 ~5× faster than
    # optimize=True, for files no larger (median cut spends its palette on the antialiasing's blends).
    image = rgb.quantize(colors=256, method=Image.Quantize.FASTOCTREE)
    tmp = temp_path(path)
    image.save(tmp, format="PNG", compress_level=6)
    commit(tmp, path)
