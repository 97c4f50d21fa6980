"""Reports: rebuilt from the folders alone, byte for byte; figures are real PNGs; series keep extremes."""

import json
import shutil
import struct
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import invoke, urvel
from processes import file_size_limit

from urvel.analysis.figures import SIZES
from urvel.plan import build_plan
from urvel.recorders.series import COLUMNS, MAX_POINTS, SeriesRecorder, bucket_steps_for, load_series
from urvel.scenario import validate
from urvel.simulate import Simulator

SCENARIO = """
name: rep
robot: {model: ur3e, joint_velocity_limit: 0.7}
simulation: {dt: 0.01, duration: 1.5}
targets:
  t1: {joints: [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]}
singular:
  s2: [pi/3, 0, 0, -pi/2, 0, 0]
schedule:
  - {at: 0.0, target: t1}
  - {at: 0.7, target: s2}
  - {at: 1.1, reset: true}
"""


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


@pytest.fixture(scope="module")
def swept(tmp_path_factory) -> Path:
    """A 3-variant λ sweep folder through the horizontal singular configuration, then a reset."""
    tmp = tmp_path_factory.mktemp("report")
    path = tmp / "rep.yaml"
    path.write_text(textwrap.dedent(SCENARIO))
    out = tmp / "out"
    r = invoke("sweep", "lambda", str(path), "--values", "0,0.05,0.2", "--no-record", "-q", "--jobs", "1",
               "--out", str(out), cwd=tmp)  # fmt: skip
    assert r.exit_code == 0, r.output
    return out


def test_report_rebuilds_csv_and_markdown_byte_for_byte(swept, tmp_path):
    """`urvel report` on a copy of the folders alone (no CSV, no report) writes the same bytes."""
    copy = tmp_path / "copy"
    shutil.copytree(swept, copy)
    for name in ("sweep.csv", "report.md"):
        (copy / name).unlink()
    shutil.rmtree(copy / "figures")
    r = invoke("report", str(copy), cwd=tmp_path)
    assert r.exit_code == 0, r.output
    for name in ("sweep.csv", "report.md"):
        assert (copy / name).read_bytes() == (swept / name).read_bytes(), name
    for png in (swept / "figures").glob("*.png"):
        assert (copy / "figures" / png.name).read_bytes() == png.read_bytes(), png.name


def test_csv_has_axes_and_every_metric_but_no_wall_clock(swept):
    """sweep.csv: variant, λ, every deterministic summary metric, time to reach each target."""
    header = (swept / "sweep.csv").read_text().splitlines()[0].split(",")
    assert header[:2] == ["variant", "lambda"]
    summary = json.loads((swept / "lambda=0" / "summary.json").read_text())
    for key in ("final_position_error_m", "final_orientation_error_rad", "max_joint_speed_rad_s",
                "saturated_fraction", "min_manipulability", "min_position_manipulability",
                "min_orientation_manipulability", "min_sigma", "joint_limit_hits", "pinv_fallbacks"):  # fmt: skip
        assert key in header and key in summary
    assert "wall_time_s" not in header
    assert "time_to_reach_s.1.t1" in header and "time_to_reach_s.2.s2" in header


def test_figures_are_png_files_of_the_expected_size(swept):
    """Every figure is a non-empty PNG of its declared pixel size; the λ sweep has all of them."""
    figs = {p.name: p for p in (swept / "figures").glob("*.png")}
    expected = {"errors.png", "joint_speed.png", "manipulability.png", "sigma_min.png", "metrics.png"}
    assert expected <= set(figs)
    for name, path in figs.items():
        assert path.stat().st_size > 10_000, name
        assert png_size(path) == SIZES[name], name
    report = (swept / "report.md").read_text()
    for name in figs:
        assert f"(figures/{name})" in report


def test_report_md_lists_each_variant_with_its_numbers(swept):
    """report.md has a row per variant with final errors, peak speed, saturation, min w and fallbacks."""
    report = (swept / "report.md").read_text()
    results = report.split("## Results", 1)[1].splitlines()  # the whole run's table, after the segments
    for lam in ("0", "0.05", "0.2"):
        s = json.loads((swept / f"lambda={lam}" / "summary.json").read_text())
        row = next(line for line in results if line.startswith(f"| λ={lam} |"))
        assert f"{s['final_position_error_m']:.2e}" in row
        assert f"{s['max_joint_speed_rad_s']:.3f}" in row
        assert f"{s['min_manipulability']:.2e}" in row
        assert f" {s['pinv_fallbacks']} " in row
    assert "## Time to reach each target" in report


def test_report_of_a_single_run_folder(tmp_path):
    """`urvel report` on a `urvel run` folder draws its figures and report.md, and no CSV."""
    path = tmp_path / "rep.yaml"
    path.write_text(textwrap.dedent(SCENARIO))
    r = invoke("run", str(path), "--no-mcap", "--no-rrd", "-q", "--out", str(tmp_path / "one"), cwd=tmp_path)
    assert r.exit_code == 0, r.output
    r = invoke("report", str(tmp_path / "one"), cwd=tmp_path)
    assert r.exit_code == 0, r.output
    assert (tmp_path / "one" / "report.md").is_file() and not (tmp_path / "one" / "sweep.csv").exists()
    assert png_size(tmp_path / "one" / "figures" / "errors.png") == SIZES["errors.png"]


def test_report_of_a_folder_without_runs_is_bad_input(tmp_path):
    """A folder with no summary.json anywhere: one error line, exit 2."""
    (tmp_path / "empty").mkdir()
    r = invoke("report", str(tmp_path / "empty"), cwd=tmp_path)
    assert r.exit_code == 2 and r.output.startswith("error: ") and "not a run or sweep folder" in r.output


def _series(plan, chunk_steps: int, max_points: int = MAX_POINTS) -> dict:
    rec = SeriesRecorder(plan, Path("unused"), max_points)
    samples = {"qd": [], "sigma": [], "e": []}
    sim = Simulator([plan], chunk_steps)
    for (c,) in sim:
        rec.write(c)
        samples["qd"].append(np.abs(c.qd).max(axis=1))
        samples["sigma"].append(c.sigma[:, -1])
        samples["e"].append(c.position_error_m)
    return rec.arrays(), {k: np.concatenate(v) for k, v in samples.items()}


def test_series_do_not_depend_on_chunk_edges_and_keep_extremes():
    """Decimated series are the same for any chunk size, and keep each bucket's max |qd| and min σ."""
    data = validate(yaml.safe_load(textwrap.dedent(SCENARIO)), "<test>")
    plan = build_plan(data)
    a, raw = _series(plan, 1000, max_points=40)
    b, _ = _series(plan, 7, max_points=40)
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    n = bucket_steps_for(plan.n_steps, 40)
    assert n == 4 and len(a["t_s"]) == 38  # 150 samples in buckets of 4: 37 full, 1 of 2
    assert a["max_abs_qd_rad_s"].max() == raw["qd"].max()
    assert a["sigma_min"].min() == raw["sigma"].min()
    assert np.array_equal(a["position_error_m"], np.maximum.reduceat(raw["e"], np.arange(0, 150, 4)))
    assert np.array_equal(a["t_s"], np.round(np.arange(0, 150, 4) * 0.01 * 1e9) / 1e9)
    assert a["reset"].any() and not a["reset"][0]


def test_series_file_is_small_and_loads(swept):
    """series.npz holds at most MAX_POINTS points per curve and loads with plain numpy."""
    s = load_series(swept / "lambda=0.05" / "series.npz")
    assert 0 < len(s["t_s"]) <= MAX_POINTS
    assert list(s["goal_names"]) == ["t1", "s2"] and float(s["v_max_rad_s"].max()) == 0.7


def test_series_file_holds_the_named_columns_in_order(swept):
    """series.npz: one array per named column, in the table's order and stored type, then the scalars."""
    with np.load(swept / "lambda=0" / "series.npz", allow_pickle=False) as data:
        files = data.files
        dtypes = {k: data[k].dtype for k in files}
    stored = [c.name for c in COLUMNS if c.stored]
    assert files[: len(stored)] == stored
    assert files[len(stored) :] == ["bucket_steps", "dt_s", "v_max_rad_s", "goal_names", "tolerance_m",
                                     "tolerance_rad"]  # fmt: skip
    assert dtypes["reset"] == np.bool_ and dtypes["goal"] == np.int32 and dtypes["t_s"] == np.float64


def test_a_report_that_cannot_write_is_one_line_and_keeps_the_old_figures(swept, tmp_path):
    """`urvel report` on a full disk (a file size limit): exit 1, one `error:` line naming the file, and
    every figure and report.md of the earlier build still there, byte for byte."""
    copy = tmp_path / "copy"
    shutil.copytree(swept, copy)
    before = {p.name: p.read_bytes() for p in (copy / "figures").glob("*.png")}
    report = (copy / "report.md").read_bytes()
    limit = (copy / "sweep.csv").stat().st_size + 100  # sweep.csv fits; the first figure does not
    assert min(len(b) for b in before.values()) > limit
    proc = urvel("report", str(copy), "-q", cwd=tmp_path, preexec_fn=file_size_limit(limit))
    assert proc.wait(timeout=300) == 1
    err = proc.stderr.read()
    assert (
        err.count("\n") == 1 and err.startswith(f"error: {copy}/") and err.endswith(": File too large\n")
    ), err
    assert {p.name: p.read_bytes() for p in (copy / "figures").glob("*.png")} == before
    assert (copy / "report.md").read_bytes() == report
