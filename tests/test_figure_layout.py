"""The figures' fixed layout (urvel.analysis.figures.layout): nothing clipped, nothing overlapping."""

import textwrap
from pathlib import Path

import numpy as np
import pytest
from helpers import invoke
from PIL import Image
from test_report import SCENARIO  # a 3-segment λ sweep: through a singular configuration, then reset

from urvel.analysis.figures import base, layout
from urvel.analysis.figures.metric_panels import MAX_LABELS

FEW = "0,0.05,0.2"  # a legend
MANY = ",".join(f"{v:g}" for v in [0.0, *np.geomspace(1e-3, 0.2, 15).round(6)])  # a colour bar, 16 labels


def _sweep(tmp: Path, values: str) -> Path:
    (tmp / "rep.yaml").write_text(textwrap.dedent(SCENARIO))
    r = invoke("sweep", "lambda", str(tmp / "rep.yaml"), "--values", values, "--no-record", "-q",
               "--jobs", "1", "--out", str(tmp / "out"), cwd=tmp)  # fmt: skip
    assert r.exit_code == 0, r.output
    return tmp / "out"


@pytest.fixture(scope="module")
def many(tmp_path_factory) -> Path:
    """A λ sweep folder of 16 variants: its figures have a colour bar."""
    return _sweep(tmp_path_factory.mktemp("many"), MANY)


@pytest.fixture(scope="module", params=["legend", "colorbar"])
def figures(request, many, tmp_path_factory) -> Path:
    """The figures folder of a λ sweep of 3 variants (a legend) or 16 (a colour bar)."""
    if request.param == "colorbar":
        return many / "figures"
    return _sweep(tmp_path_factory.mktemp("few"), FEW) / "figures"


def test_nothing_is_drawn_at_the_edge_of_any_figure(figures):
    """Every figure's outer 2 pixels are background: no label, legend or colour bar is cut by its edge."""
    pngs = sorted(figures.glob("*.png"))
    assert {p.name for p in pngs} >= {"errors.png", "joint_speed.png", "metrics.png", "tradeoff.png"}
    for png in pngs:
        rgb = np.asarray(Image.open(png).convert("RGB")).astype(int)
        edge = np.concatenate([rgb[:2].reshape(-1, 3), rgb[-2:].reshape(-1, 3),
                               rgb[:, :2].reshape(-1, 3), rgb[:, -2:].reshape(-1, 3)])  # fmt: skip
        assert (edge.min(axis=1) >= 250).all(), png.name  # white, up to the palette's rounding


def _extents(fig):
    renderer = fig.canvas.get_renderer()
    panels = [ax for ax in fig.axes if ax.get_visible() and ax.get_label() != layout.COLORBAR]
    return renderer, panels


@pytest.mark.parametrize("n", [3, 20])
def test_panels_their_text_the_legend_and_the_colour_bar_stay_apart_and_inside(n):
    """After the layout, each panel with its tick labels, axis labels and title lies inside the figure
    and clear of the others; the legend (3 variants, long labels) or colour bar (20) clears every panel."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    class Run:
        def __init__(self, i):
            self.axes = {"controller.lambda": f"{0.0123456 * i:.6f}"}

    class Study:
        axes = ("controller.lambda",)
        runs = [Run(i) for i in range(n)]

    fig, axes = base.figure("joint_speed.png", 2)
    FigureCanvasAgg(fig)
    t = np.linspace(0, 62, 400)
    lines = [axes[0].plot(t, np.exp(-t / (i + 1)), label=f"a long label λ={i}")[0] for i in range(n)]
    for ax in axes:
        ax.plot(t, 1e-6 + np.exp(-t), color="k")
    axes[1].set_yscale("log")
    axes[0].set_ylabel("max_i |qd_i| [rad/s]")
    axes[1].set_ylabel("max_i |u_i| [rad/s]")
    axes[1].set_xlabel("t [s]")
    base.legend(fig, axes, Study(), lines)  # type: ignore[arg-type]
    layout.apply(fig)
    fig.canvas.draw()
    renderer, panels = _extents(fig)
    boxes = [ax.get_tightbbox(renderer) for ax in panels]
    inside = fig.bbox.padded(0.5)
    for box in boxes:
        assert inside.contains(box.x0, box.y0) and inside.contains(box.x1, box.y1)
    assert not boxes[0].overlaps(boxes[1])
    others = [ax.get_tightbbox(renderer) for ax in fig.axes if ax.get_label() == layout.COLORBAR]
    others += [legend.get_window_extent(renderer) for legend in fig.legends]
    assert len(others) == 1
    for other in others:
        assert inside.contains(other.x0, other.y0) and inside.contains(other.x1, other.y1)
        assert not any(other.overlaps(ax.get_window_extent(renderer)) for ax in panels)


def test_metrics_labels_at_most_a_few_swept_values_on_the_lowest_panels_only(many):
    """metrics.png of a 16-variant sweep: x tick labels on the lowest panel of each column only, at most
    MAX_LABELS each, all of them swept values; a grid line at every swept value of every panel."""
    from matplotlib.collections import LineCollection

    from urvel.analysis.figures import metric_panels
    from urvel.analysis.study import load_study

    study = load_study(many)
    values = {run.axes["lambda"] for run in study.runs}
    fig, axes = base.figure("metrics.png", metric_panels.ROWS, 5)
    visible = list(axes[:9])
    for ax in axes[9:]:
        ax.set_visible(False)
    x = metric_panels.x_of(study)
    metric_panels._swept_axis(visible, study, metric_panels.numeric_axis(study), x)
    for i, ax in enumerate(visible):
        labelled = ax.xaxis.get_tick_params()["labelbottom"]
        assert labelled == (i + 5 >= len(visible))
        texts = [t.get_text() for t in ax.get_xticklabels()]
        if labelled:
            assert 0 < len(texts) <= MAX_LABELS and set(texts) <= values
        grids = [c for c in ax.collections if isinstance(c, LineCollection)]
        assert sorted(seg[0][0] for seg in grids[0].get_segments()) == sorted(x)
    base.plt().close(fig)
