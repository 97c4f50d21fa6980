"""The report's figures (PNG), drawn with matplotlib from each run's series.npz and summary.json.

``base``: what every figure shares (sizes, colours, legend, saving); ``time_series``: curves against
time; ``metric_panels``: metrics.png, the summary metrics against the swept value; ``statistics``: a
Monte-Carlo sweep's shares and distributions, in place of the others; ``lab``: a single run's joints.png;
``tradeoff``: a λ sweep's error against peak command into a singular configuration; ``layout``: where
the panels go, measured once from the text around them; ``ticks``: log axes made cheaper to draw
(plain labels, only the ticks in view); ``parallel``: each figure drawn in a forked child.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from urvel.analysis.figures.base import SIZES, series_runs
from urvel.analysis.figures.lab import joints_figure
from urvel.analysis.figures.metric_panels import metric_figure
from urvel.analysis.figures.parallel import parallel, submit
from urvel.analysis.figures.statistics import statistics_figures
from urvel.analysis.figures.time_series import limit_line, time_figure, tolerance_lines
from urvel.analysis.figures.tradeoff import TRADEOFF, curves, tradeoff_figure

if TYPE_CHECKING:
    from urvel.analysis.study import Study

__all__ = ["SIZES", "drop_stale", "make_figures"]


# Relative cost of each figure (CPU seconds of its child in a 32-variant λ sweep's report). The
# children get the costliest first, so that the last to end is a short one (longest job first).
COST = {"metrics.png": 1.8, "errors.png": 1.0, "joint_speed.png": 1.0, "manipulability.png": 0.9,
        "tradeoff.png": 0.6, "sigma_min.png": 0.6, "damping.png": 0.6}  # fmt: skip


@parallel  # each figure is built and rendered in a child process (up to one per core)
def make_figures(study: Study, out: Path) -> list[tuple[str, str, str]]:
    """Draw every figure into ``out``; returns (file, caption, one-line description) for report.md.
    Figures of an earlier build that this one does not draw are removed once every figure is written
    (``drop_stale``), so that a failed build keeps the figures it had."""
    out.mkdir(parents=True, exist_ok=True)
    made: list[tuple[str, str, str]] = []
    if study.is_random:  # hundreds of samples: their statistics, not a line each
        return statistics_figures(study, out)
    if not series_runs(study):
        return made
    jobs: dict[str, Callable[[], object]] = {}  # file -> what draws and saves it
    jobs["errors.png"] = partial(
        time_figure,
        study,
        "errors.png",
        [("position_error_m", "‖e_pos‖ [m]", True), ("orientation_error_rad", "θ = ‖e_ori‖ [rad]", True)],
        out,
        tolerance_lines(study),
    )
    made.append(("errors.png", "Position and orientation error",
                 "‖t_d − t‖ and the rotation angle θ against time (log scale; dashed: the tolerance). "
                 "Dotted lines: a new target; grey: reset."))  # fmt: skip
    jobs["joint_speed.png"] = partial(
        time_figure,
        study,
        "joint_speed.png",
        [
            ("max_abs_qd_rad_s", "max_i |qd_i| [rad/s]", False),
            ("max_abs_u_rad_s", "max_i |u_i| [rad/s]", True),
        ],
        out,
        limit_line(study),
    )
    made.append(("joint_speed.png", "Joint speed",
                 "Top: the largest joint speed after the velocity limit (dashed). Bottom: the largest "
                 "command before the limit, log scale."))  # fmt: skip
    jobs["manipulability.png"] = partial(
        time_figure,
        study,
        "manipulability.png",
        [("w_position", "w_position = √det(J_p J_pᵀ)", None), ("w_orientation", "w_orientation = √det(J_o J_oᵀ)", None)],
        out,
    )  # fmt: skip
    made.append(("manipulability.png", "Manipulability",
                 "The exercise's two gauges: translational and rotational manipulability against time "
                 "(per point: the minimum over its samples). Dash-dotted lines: a schedule event sets "
                 "new gains (named)."))  # fmt: skip
    jobs["sigma_min.png"] = partial(
        time_figure, study, "sigma_min.png", [("sigma_min", "σ_min of J", True)], out
    )
    made.append(("sigma_min.png", "Smallest singular value",
                 "σ_min of J against time (log scale): how close the arm comes to a singular configuration."))  # fmt: skip
    if any(np.ptp(s["lam"]) > 0 for _, s, _ in series_runs(study)):
        jobs["damping.png"] = partial(time_figure, study, "damping.png", [("lam", "λ_k", False)], out)
        made.append(("damping.png", "Damping", "λ_k against time (per point: the largest over its samples)."))
    if not study.is_sweep and (lab := joints_figure(study, out)) is not None:
        made.append(lab)
    if study.is_sweep and (found := curves(study)):
        jobs["tradeoff.png"] = partial(tradeoff_figure, study, found, out)
        made.append(TRADEOFF)
    if study.is_sweep:
        jobs["metrics.png"] = partial(metric_figure, study, out)
        made.append(("metrics.png", "Metrics against the swept value",
                     "Each summary metric of each variant against its swept value."))  # fmt: skip
    for name in sorted(jobs, key=lambda n: -COST.get(n, 1.0)):
        submit(jobs[name], out / name)
    return made


def drop_stale(out: Path, made: list[tuple[str, str, str]]) -> None:
    """Remove the PNGs in ``out`` that ``made`` does not list (the figures folder is the report's own)."""
    keep = {name for name, _, _ in made}
    for old in out.glob("*.png"):
        if old.name not in keep:
            old.unlink()
