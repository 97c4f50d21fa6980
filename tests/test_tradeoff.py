"""tradeoff.png of a λ sweep: one point per λ from the singular segment's own metrics, the smallest λ
whose command stays within the limit picked, checked against each variant's series.npz."""

import textwrap
from pathlib import Path

import numpy as np
import pytest
from helpers import invoke
from test_report import png_size

from urvel.analysis.figures import SIZES
from urvel.analysis.figures.tradeoff import LABEL_GAP, curves, labelled, smallest_within
from urvel.analysis.study import load_study

SCENARIO = """
name: trade
robot: {model: ur3e, joint_velocity_limit: 0.7}
simulation: {dt: 0.01, duration: 4.0}
targets:
  t1: {joints: [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]}
singular:
  s2: [pi/3, 0, 0, -pi/2, 0, 0]
schedule:
  - {at: 0.0, target: t1}
  - {at: 1.0, target: s2}
  - {at: 3.0, target: t1}
"""
LAMBDAS = "0,0.01,0.05,0.2,0.5"


@pytest.fixture(scope="module")
def swept(tmp_path_factory) -> Path:
    """A λ sweep that drives into s2 from t1 and back."""
    tmp = tmp_path_factory.mktemp("trade")
    (tmp / "trade.yaml").write_text(textwrap.dedent(SCENARIO))
    r = invoke("sweep", "lambda", str(tmp / "trade.yaml"), "--values", LAMBDAS, "--no-record", "-q",
               "--jobs", "1", "--out", str(tmp / "out"), cwd=tmp)  # fmt: skip
    assert r.exit_code == 0, r.output
    return tmp / "out"


def _has_segment_metrics(study) -> bool:
    return all("max_command_rad_s" in s for r in study.runs for s in r.segments)


def test_without_per_segment_metrics_there_is_no_tradeoff(swept):
    """Summaries without per-segment metrics (older run folders) give no curve and no tradeoff.png;
    with them, the figure is drawn at its size and shown in report.md."""
    study = load_study(swept)
    if _has_segment_metrics(study):
        assert png_size(swept / "figures" / "tradeoff.png") == SIZES["tradeoff.png"]
        assert "(figures/tradeoff.png)" in (swept / "report.md").read_text()
    else:
        assert curves(study) == {} and not (swept / "figures" / "tradeoff.png").exists()


def test_tradeoff_points_are_the_singular_segments_metrics(swept):
    """One point per λ, in λ order, each the final position error and peak command of the segment into
    s2 (not of the segments into t1)."""
    study = load_study(swept)
    if not _has_segment_metrics(study):
        pytest.skip("summary.json has no per-segment metrics yet")
    ((target, points),) = curves(study).items()
    assert target == "s2" and [p[0] for p in points] == [float(v) for v in LAMBDAS.split(",")]
    for run, (_, err, u) in zip(study.runs, points, strict=True):
        (seg,) = [s for s in run.segments if s["target"] == "s2"]
        assert (err, u) == (seg["final_position_error_m"], seg["max_command_rad_s"])


def test_the_ringed_lambda_is_the_smallest_within_the_limit_by_the_series(swept):
    """Recomputed from each variant's series.npz (every sample kept at this length): the peak command in
    the s2 segment is the point's, and the ringed λ is the first whose peak is within the limit."""
    study = load_study(swept)
    if not _has_segment_metrics(study):
        pytest.skip("summary.json has no per-segment metrics yet")
    (points,) = curves(study).values()
    peaks = []
    for run in study.runs:
        s = run.series
        assert int(s["bucket_steps"]) == 1
        (seg,) = [x for x in run.segments if x["target"] == "s2"]
        inside = (s["t_s"] >= seg["start_s"]) & (s["t_s"] < seg["end_s"])
        peaks.append(float(s["max_abs_u_rad_s"][inside].max()))
    assert peaks == pytest.approx([p[2] for p in points], rel=1e-12)
    best = smallest_within(points, 0.7)
    assert best is not None and 0 < best  # the sweep has both kinds
    assert best == next(i for i, u in enumerate(peaks) if u <= 0.7)


def test_lambda_labels_leave_out_only_points_whose_label_would_overlap_one():
    """Of 32 points crowded as a λ sweep's are, the ends and the ringed one are labelled; no two labels
    share a spot (within the gap on both log axes) unless one was asked for; and every point left out
    would have shared one."""
    rng = np.random.default_rng(4)
    u = np.concatenate([[1.2e4], 0.7 + 0.05 * rng.random(31)])
    err = np.sort(10 ** rng.uniform(-4.5, -1.5, 32))[::-1]
    keep = (0, 31, 17)
    shown = labelled(u, err, keep)
    x, y = np.log10(u), np.log10(err)
    gap_x, gap_y = LABEL_GAP[0] * max(np.ptp(x), 1.0), LABEL_GAP[1] * max(np.ptp(y), 1.0)

    def apart(i, j):
        return abs(x[i] - x[j]) >= gap_x or abs(y[i] - y[j]) >= gap_y

    assert set(keep) <= set(shown) and shown == sorted(shown)
    free = [i for i in shown if i not in keep]
    assert all(apart(i, j) for i in free for j in shown if j != i)
    assert all(not all(apart(i, j) for j in shown) for i in set(range(32)) - set(shown))
    assert 8 < len(shown) < 32  # some left out, most kept
