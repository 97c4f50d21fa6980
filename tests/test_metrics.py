"""The metrics table: every entry reaches summary.json, sweep.csv, report.md and the terminal; folds are
independent of chunk edges; units are in the names and headers; a new entry is all a new metric needs."""

import json
import struct
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import invoke

from urvel.analysis import metrics
from urvel.analysis.figures import SIZES
from urvel.analysis.figures.metric_panels import metric_figure
from urvel.analysis.markdown import markdown
from urvel.analysis.metrics import METRICS, Fold, FromRun, Metric
from urvel.analysis.study import load_study
from urvel.analysis.table import csv_text
from urvel.plan import build_plan
from urvel.recorders.summary import SummaryRecorder
from urvel.scenario import validate
from urvel.simulate import Simulator
from urvel.streams import concat
from urvel.sweeps.variants import plan_sweep, run_sweep

SCENARIO = """
name: met
robot: {model: ur3e, joint_velocity_limit: 0.7}
simulation: {dt: 0.01, duration: 1.2}
targets:
  t1: {joints: [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]}
singular:
  s2: [pi/3, 0, 0, -pi/2, 0, 0]
schedule:
  - {at: 0.0, target: t1}
  - {at: 0.6, target: s2}
  - {at: 0.9, reset: true}
"""
UNIT_SUFFIX = {"m": "_m", "rad": "_rad", "rad/s": "_rad_s", "s": "_s"}


def _scenario_file(tmp: Path) -> Path:
    path = tmp / "met.yaml"
    path.write_text(textwrap.dedent(SCENARIO))
    return path


def _sweep(tmp: Path) -> Path:
    out = tmp / "sweep"
    r = invoke("sweep", "lambda", str(_scenario_file(tmp)), "--values", "0,0.1", "--no-record", "-q",
               "--jobs", "1", "--out", str(out), cwd=tmp)  # fmt: skip
    assert r.exit_code == 0, r.output
    return out


@pytest.fixture(scope="module")
def swept(tmp_path_factory) -> Path:
    """A 2-variant λ sweep folder."""
    return _sweep(tmp_path_factory.mktemp("metrics"))


def _results_header(report: str) -> list[str]:
    lines = report.splitlines()
    row = lines[lines.index("## Results") + 2]
    return [c.strip() for c in row.strip("|").split(" | ")]


def test_summary_json_holds_every_metric_in_table_order(swept):
    """summary.json: name, robot, version, then every metric of the table in its order, then segments."""
    for run in ("lambda=0", "lambda=0.1"):
        summary = json.loads((swept / run / "summary.json").read_text())
        expected = ["name", "robot", "urvel_version", *(m.key for m in METRICS), "segments", "wall_time_s"]
        assert list(summary) == expected


def test_sweep_csv_and_report_md_show_every_column(swept):
    """sweep.csv has every metric column in column order; report.md's table every header, and the note."""
    header = (swept / "sweep.csv").read_text().splitlines()[0].split(",")
    keys = [m.key for m in metrics.columns()]
    assert header[2 : 2 + len(keys)] == keys
    assert [m.column for m in metrics.columns()] == sorted(m.column for m in metrics.columns())
    report = (swept / "report.md").read_text()
    assert _results_header(report) == ["variant", *(m.header for m in metrics.table())]
    assert metrics.notes() in report.splitlines()


def test_fold_of_chunks_equals_the_metric_over_the_whole_run():
    """Every folded metric is the same for any chunk size, and equals its reduction over the joined run."""
    plan = build_plan(validate(yaml.safe_load(textwrap.dedent(SCENARIO)), "<test>"))
    results, chunks = [], []
    for chunk_steps in (7, 1000):
        rec = SummaryRecorder(plan, Path("unused"))
        sim = Simulator([plan], chunk_steps)
        chunks = [c for (c,) in sim]
        for c in chunks:
            rec.write(c)
        results.append(rec.result(sim.final[0]))
    whole = SummaryRecorder(plan, Path("unused"))
    run = concat(chunks)
    whole.write(run)
    results.append(whole.result(sim.final[0]))
    assert results[0] == results[1] == results[2]
    s = results[0]
    assert s["max_joint_speed_rad_s"] == float(np.abs(run.qd).max())
    assert s["min_sigma"] == float(run.sigma[:, -1].min())
    assert s["pinv_fallbacks"] == int(run.fallback.sum()) and s["steps"] == len(run) == 120
    assert s["saturated_fraction"] == int(run.saturated.sum()) / len(run)
    assert s["targets_reached"] == sum(seg["reached_s"] is not None for seg in s["segments"])


def test_units_are_in_keys_and_headers():
    """A metric with a unit ends its key with the unit and shows it in [brackets] in its header and panel."""
    for m in METRICS:
        if m.unit:
            assert m.key.endswith(UNIT_SUFFIX[m.unit]), m.key
            for title in (m.header, m.plot):
                assert title is None or f"[{m.unit}]" in title, (m.key, title)
        else:
            assert not any(m.key.endswith(s) for s in UNIT_SUFFIX.values()), m.key


def test_the_table_is_well_formed():
    """Keys and columns are unique; a table column has both headers; a joined run row follows a row."""
    assert len({m.key for m in METRICS}) == len(METRICS)
    cols = [m.column for m in METRICS if m.column is not None]
    assert len(set(cols)) == len(cols)
    for m in METRICS:
        assert m.meaning and isinstance(m.compute, Fold | FromRun)
        assert (m.header is None) == (m.short is None), m.key
        assert m.header is None or m.column is not None, m.key
    rows = metrics.run_rows()
    assert rows and rows[0].run_join is None


def test_run_table_prints_each_run_metric(tmp_path):
    """`urvel run` prints a row for every metric with a run label, its value formatted with its unit."""
    out = tmp_path / "one"
    r = invoke("run", str(_scenario_file(tmp_path)), "--no-mcap", "--no-rrd", "--out", str(out), cwd=tmp_path)
    assert r.exit_code == 0, r.output
    summary = json.loads((out / "summary.json").read_text())
    lines = r.output.splitlines()
    for m in metrics.run_rows():
        value = format(summary[m.key], m.run_fmt) + (f" {m.unit}" if m.unit else "")
        assert any(m.run_label in line and value in line for line in lines), (m.key, value)
    row = next(line for line in lines if "min w_position / w_orientation" in line)
    assert (
        f"{summary['min_position_manipulability']:.3e} / {summary['min_orientation_manipulability']:.3e}"
        in row
    )


def test_a_new_entry_reaches_every_output(tmp_path, monkeypatch):
    """One more entry in METRICS is a summary key, a CSV column, a report column and note, a panel, a row."""
    extra = Metric("max_damping", "", "the largest damping λ_k", Fold("max", lambda c: float(c.lam.max())),
                   column=95, header="max λ", short="max λ", fmt=".3f", note="λ is the damping",
                   plot="max λ_k", run_label="max damping", run_fmt=".3f")  # fmt: skip
    monkeypatch.setattr(metrics, "METRICS", (*METRICS, extra))
    out = tmp_path / "sweep"  # run in this process, so that its recorders see the longer table
    assert not run_sweep(
        plan_sweep("lambda", _scenario_file(tmp_path), "0,0.1", None), out, jobs=1, progress=False
    )
    summary = json.loads((out / "lambda=0.1" / "summary.json").read_text())
    assert list(summary)[-3] == "max_damping" and summary["max_damping"] == 0.1
    study = load_study(out)  # the metric outputs only: the time figures do not read the table
    header = csv_text(study).splitlines()[0].split(",")
    assert header.index("max_damping") == header.index("max_condition_number") + 1
    report = markdown(study, [])
    assert "max λ" in _results_header(report) and "; λ is the damping;" in report
    png = metric_figure(study, tmp_path).read_bytes()  # 8 panels now, in the same pixel size
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and struct.unpack(">II", png[16:24]) == SIZES["metrics.png"]
    r = invoke("run", str(_scenario_file(tmp_path)), "--no-mcap", "--no-rrd", "--out", str(tmp_path / "one"),
               cwd=tmp_path)  # fmt: skip
    assert r.exit_code == 0 and "max damping" in r.output


def _modules_after_import(module: str) -> set[str]:
    code = f"import sys, {module}; print(' '.join(m for m in sys.modules if m.startswith('urvel')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    return set(out.split())


def test_metrics_is_a_leaf_and_figures_do_not_import_the_report():
    """analysis.metrics imports no other urvel module; the figures import neither report.md nor the CSV."""
    assert _modules_after_import("urvel.analysis.metrics") == {
        "urvel",
        "urvel.analysis",
        "urvel.analysis.metrics",
    }
    loaded = _modules_after_import("urvel.analysis.figures")
    assert not loaded & {"urvel.analysis.report", "urvel.analysis.markdown", "urvel.analysis.table"}
