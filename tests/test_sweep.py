"""Sweeps: variants are validated scenarios, run batched or in parallel with the same bits as alone."""

import csv
import json
import textwrap
from pathlib import Path

import numpy as np
import pytest
from helpers import invoke

from urvel.recorders.series import load_series
from urvel.runs.runner import Outputs, run_plans
from urvel.simulate import group
from urvel.sweeps.batches import MAX_BATCH, MIN_BATCH_S, RUN_STEP_S, batches
from urvel.sweeps.variants import plan_sweep, run_sweep

# 1.2 s at dt = 0.01: a target, then the exercise's horizontal singular configuration as a goal.
TINY = """
name: tiny
robot: {model: ur3e, joint_velocity_limit: 0.7}
simulation: {dt: 0.01, duration: 1.2, initial: [0, -pi/2, pi/2, -pi/2, -pi/2, 0]}
controller: {lambda: 0.05}
targets:
  t1: {joints: [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]}
singular:
  s1: [0, -pi/2, 0, -pi/2, 0, 0]
  s2: [pi/3, 0, 0, -pi/2, 0, 0]
schedule:
  - {at: 0.0, target: t1}
  - {at: 0.6, target: s2}
sweep:
  controller.lambda: [0.0, 0.1]
  controller.velocity_limit: [clip, scale]
"""
VOLATILE = {"wall_time_s"}  # the only field that may differ between identical runs


@pytest.fixture
def tiny(tmp_path) -> Path:
    path = tmp_path / "tiny.yaml"
    path.write_text(textwrap.dedent(TINY))
    return path


def summary(folder: Path) -> dict:
    data = json.loads((folder / "summary.json").read_text())
    return {k: v for k, v in data.items() if k not in VOLATILE}


def same_series(a: Path, b: Path) -> bool:
    sa, sb = load_series(a / "series.npz"), load_series(b / "series.npz")
    return sa.keys() == sb.keys() and all(np.array_equal(sa[k], sb[k]) for k in sa)


def read_csv(path: Path) -> list[dict]:
    with path.open() as f:
        return list(csv.DictReader(f))


def test_lambda_sweep_writes_one_folder_and_row_per_value(tiny, tmp_path):
    """A 3-value λ sweep gives 3 run folders and a 3-row CSV whose λ column holds the values."""
    out = tmp_path / "out"
    r = invoke(
        "sweep",
        "lambda",
        str(tiny),
        "--values",
        "0,0.02,0.2",
        "--no-record",
        "--jobs",
        "1",
        "--out",
        str(out),
        cwd=tmp_path,
    )
    assert r.exit_code == 0, r.output
    folders = sorted(p.name for p in out.iterdir() if p.is_dir() and p.name != "figures")
    assert folders == ["lambda=0", "lambda=0.02", "lambda=0.2"]
    rows = read_csv(out / "sweep.csv")
    assert [float(row["lambda"]) for row in rows] == [0.0, 0.02, 0.2]
    for row in rows:
        assert row["variant"] == f"lambda={row['lambda']}"
        resolved = (out / row["variant"] / "scenario.yaml").read_text()
        assert f"lambda: {float(row['lambda'])}" in resolved
    assert "wall_time_s" not in rows[0]
    assert (out / "report.md").is_file()


def test_default_output_folder_is_named_after_scenario_and_axis(tiny, tmp_path):
    """Without --out a λ sweep writes recordings/<name>-sweep-lambda/."""
    r = invoke(
        "sweep", "lambda", str(tiny), "--values", "0.1", "--no-record", "-q", "--jobs", "1", cwd=tmp_path
    )
    assert r.exit_code == 0, r.output
    assert (tmp_path / "recordings" / "tiny-sweep-lambda" / "lambda=0.1" / "summary.json").is_file()


def test_each_variant_equals_the_same_scenario_run_alone(tiny, tmp_path):
    """Every variant's summary and series equal those of `urvel run --set` with that value."""
    out = tmp_path / "sweep"
    r = invoke("sweep", "lambda", str(tiny), "--values", "0,0.05", "--no-record", "-q", "--jobs", "1",
               "--out", str(out), cwd=tmp_path)  # fmt: skip
    assert r.exit_code == 0, r.output
    for lam in ("0", "0.05"):
        alone = tmp_path / f"alone-{lam}"
        r = invoke("run", str(tiny), "--set", f"controller.lambda={lam}", "--no-mcap", "--no-rrd", "-q",
                   "--out", str(alone), cwd=tmp_path)  # fmt: skip
        assert r.exit_code == 0, r.output
        assert summary(out / f"lambda={lam}") == summary(alone)
        assert same_series(out / f"lambda={lam}", alone)


def test_batched_sweeps_equal_sequential_runs(tiny, tmp_path):
    """A grid run as one batch gives the bits of each variant run on its own (the Dask executor is held
    to the same in tests/test_dask.py)."""
    sweep = plan_sweep("grid", tiny)
    assert len(sweep.variants) == 4
    out = tmp_path / "sweep"
    assert run_sweep(sweep, out, jobs=1, progress=False) is False
    for v in sweep.variants:
        alone = tmp_path / "alone" / v.label
        run_plans([v.plan], [alone], Outputs(mcap=False, rrd=False))
        assert summary(out / v.label) == summary(alone), v.label
        assert same_series(out / v.label, alone), v.label
    # the variants differ from each other, so equality above is not trivial
    assert len({json.dumps(summary(out / v.label)) for v in sweep.variants}) == 4


@pytest.mark.parametrize(("duration", "workers"), [(1.2, 2), (400.0, 3), (4000.0, 2)])
def test_batches_hold_whole_compatible_variants_and_a_second_of_work(tiny, duration, workers):
    """Batches cover every variant once, never mix step counts, hold at most MAX_BATCH variants and at
    least half of MIN_BATCH_S of estimated work unless their group is one batch, and a group of enough
    work gives every worker a batch."""
    lams = ",".join(str(k / 100) for k in range(40))
    plans = [v.plan for v in plan_sweep("lambda", tiny, lams, [f"simulation.duration={duration}"]).variants]
    plans += [v.plan for v in plan_sweep("lambda", tiny, "0,0.5", ["simulation.duration=0.8"]).variants]
    parts = batches(plans, Outputs(mcap=False, rrd=False), workers)
    assert sorted(i for p in parts for i in p) == list(range(len(plans)))
    for members in (set(g) for g in group(plans)):
        mine = [p for p in parts if p[0] in members]
        assert all(set(p) <= members and len(p) <= MAX_BATCH for p in mine)
        variant_s = plans[mine[0][0]].n_steps * RUN_STEP_S[False]
        if len(mine) > 1:
            assert all(len(p) * variant_s >= MIN_BATCH_S / 2 for p in mine)
        if len(members) * variant_s >= 2 * workers * MIN_BATCH_S:
            assert len(mine) >= workers
    assert len(parts) > 2 if duration > 100 else len(parts) == 2


def test_weights_sweep_sets_both_gain_matrices(tiny, tmp_path):
    """`a:b` sets K_position = a·I and K_orientation = b·I, and the CSV carries both numbers."""
    out = tmp_path / "w"
    r = invoke(
        "sweep",
        "weights",
        str(tiny),
        "--values",
        "1:0.1,2:1",
        "--no-record",
        "-q",
        "--out",
        str(out),
        cwd=tmp_path,
    )
    assert r.exit_code == 0, r.output
    sweep = plan_sweep("weights", tiny, "1:0.1,2:1")
    K = [(v.plan.K_position, v.plan.K_orientation) for v in sweep.variants]
    assert np.array_equal(K[0][0], np.eye(3)) and np.array_equal(K[0][1], 0.1 * np.eye(3))
    assert np.array_equal(K[1][0], 2 * np.eye(3)) and np.array_equal(K[1][1], np.eye(3))
    rows = read_csv(out / "sweep.csv")
    assert [(r["weights"], r["k_position"], r["k_orientation"]) for r in rows] == [
        ("1:0.1", "1.0", "0.1"),
        ("2:1", "2.0", "1.0"),
    ]


def test_any_path_sweeps_names_models_and_numbers(tiny):
    """Dotted paths take names (an initial configuration, a robot model) as well as numbers."""
    sw = plan_sweep("simulation.initial", tiny, "s1,s2")
    assert [v.label for v in sw.variants] == ["initial=s1", "initial=s2"]
    assert np.allclose(sw.variants[1].plan.q0, [np.pi / 3, 0, 0, -np.pi / 2, 0, 0])
    sw = plan_sweep("robot.model", tiny, "ur3e,ur5")
    assert [v.plan.robot.name for v in sw.variants] == ["ur3e", "ur5"]
    sw = plan_sweep("simulation.dt", tiny, "0.01,0.005")
    assert [v.plan.n_steps for v in sw.variants] == [120, 240]
    assert sw.default_out == Path("recordings/tiny-sweep-simulation.dt")


def test_grid_is_the_cartesian_product_of_the_sweep_section(tiny):
    """`grid` runs every combination of the sweep: axes; folders join the axes, each by its short key."""
    labels = [v.label for v in plan_sweep("grid", tiny).variants]
    assert labels == [
        "lambda=0,velocity_limit=clip",
        "lambda=0,velocity_limit=scale",
        "lambda=0.1,velocity_limit=clip",
        "lambda=0.1,velocity_limit=scale",
    ]


def test_values_come_from_option_then_section_then_defaults(tiny, tmp_path):
    """--values wins; without it the sweep: section; without that, the built-in λ list."""
    assert [v.label for v in plan_sweep("lambda", tiny, "0.3").variants] == ["lambda=0.3"]
    assert [v.label for v in plan_sweep("lambda", tiny).variants] == ["lambda=0", "lambda=0.1"]
    bare = tmp_path / "bare.yaml"
    bare.write_text(textwrap.dedent(TINY).split("sweep:")[0])
    labels = [v.label for v in plan_sweep("lambda", bare).variants]
    assert labels == ["lambda=0", "lambda=0.01", "lambda=0.05", "lambda=0.1", "lambda=0.2"]
    assert len(plan_sweep("weights", bare).variants) == 4


def test_variant_scenarios_are_rebuilt_not_copied(tiny):
    """A variant's scenario is validated from a rebuilt mapping: its λ is the swept one and sweep: is gone."""
    v = plan_sweep("lambda", tiny, "0.2").variants[0]
    assert v.plan.scenario.controller.lambda_ == 0.2 and v.plan.lam == 0.2
    assert v.plan.scenario.sweep == {}
    assert "sweep" not in v.data


BAD = [
    (["lambda", "--values", "0,-0.1"], "controller.lambda: Input should be greater than or equal to 0 (sweep variant lambda=-0.1)"),
    (["lambda", "--values", "0,abc"], "--values: expected numbers for lambda, got 'abc'"),
    (["controller.lamda", "--values", "0.1"], "controller.lamda: unknown key (sweep variant lamda=0.1)"),
    (["weights", "--values", "1:x"], "--values: expected position:orientation weights such as 1:0.5, got '1:x'"),
    (["weights", "--values", "1:-1"], "--values: weights must be finite, ≥ 0 and not both zero, got '1:-1'"),
    (["lambda", "--values", "0.1,0.1"], "--values: value 0.1 is given twice"),
    (["robot.model", "--values", "ur4"], "robot.model: unknown robot 'ur4'"),
    (["simulation.initial", "--values", "nowhere"], "simulation.initial: unknown configuration 'nowhere'"),
    (["simulation.duration", "--values", "0.5"], "schedule.1.at: 0.6 s is beyond the duration 0.5 s (sweep variant duration=0.5)"),
    (["grid", "--values", "1"], "--values: grid takes its axes from the scenario's sweep: section"),
    (["simulation.dt"], "--values: give values to sweep simulation.dt (or list them under sweep:)"),
]  # fmt: skip


@pytest.mark.parametrize("args, message", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_sweep_input_is_exit_2_one_line_and_writes_nothing(tiny, tmp_path, args, message):
    """Bad values, paths or pairs: one `error:` line naming file and key, exit 2, no folder."""
    out = tmp_path / "out"
    r = invoke("sweep", args[0], str(tiny), *args[1:], "--no-record", "--out", str(out), cwd=tmp_path)
    assert r.exit_code == 2, r.output
    lines = r.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {tiny}: "), r.output
    assert message in lines[0]
    assert not out.exists() and not (tmp_path / "recordings").exists()


def test_grid_without_sweep_section_is_bad_input(tmp_path):
    """`urvel sweep grid` needs a sweep: section."""
    bare = tmp_path / "bare.yaml"
    bare.write_text(textwrap.dedent(TINY).split("sweep:")[0])
    r = invoke("sweep", "grid", str(bare), "--no-record", cwd=tmp_path)
    assert r.exit_code == 2 and "sweep: no axes to sweep" in r.output


def test_weights_in_a_sweep_section_must_be_quoted_pairs(tmp_path):
    """YAML reads an unquoted 1:30 as the number 90: such a weight is refused with a hint."""
    path = tmp_path / "w.yaml"
    path.write_text(textwrap.dedent(TINY).split("sweep:")[0] + "sweep:\n  weights: [1:30]\n")
    r = invoke("sweep", "weights", str(path), "--no-record", cwd=tmp_path)
    assert r.exit_code == 2 and "quote it" in r.output
    path.write_text(textwrap.dedent(TINY).split("sweep:")[0] + "sweep:\n  weights: ['1:0.5', [2, 1]]\n")
    assert [v.label for v in plan_sweep("weights", path).variants] == ["weights=1:0.5", "weights=2:1"]


def test_rerunning_into_the_same_folder_drops_stale_variants(tiny, tmp_path):
    """A second sweep into the same folder replaces the first: no variant of the old one remains."""
    out = tmp_path / "out"
    for values in ("0,0.1,0.2", "0.05"):
        r = invoke(
            "sweep",
            "lambda",
            str(tiny),
            "--values",
            values,
            "--no-record",
            "-q",
            "--out",
            str(out),
            cwd=tmp_path,
        )
        assert r.exit_code == 0, r.output
    assert sorted(p.name for p in out.iterdir() if "=" in p.name) == ["lambda=0.05"]
    assert len(read_csv(out / "sweep.csv")) == 1


def test_record_keeps_each_variants_mcap_and_rrd_with_distinct_recording_ids(tiny, tmp_path):
    """--record (parallel here) writes run.mcap and run.rrd per variant; each .rrd has its own recording id."""
    from urvel.recorders.rerun import recording_id

    out = tmp_path / "rec"
    r = invoke(
        "sweep",
        "lambda",
        str(tiny),
        "--values",
        "0,0.1",
        "--record",
        "--jobs",
        "2",
        "-q",
        "--out",
        str(out),
        cwd=tmp_path,
    )
    assert r.exit_code == 0, r.output
    for name in ("lambda=0", "lambda=0.1"):
        assert (out / name / "run.mcap").stat().st_size > 0 and (out / name / "run.rrd").stat().st_size > 0
    ids = {recording_id(v.plan) for v in plan_sweep("lambda", tiny, "0,0.1").variants}
    assert len(ids) == 2
    r = invoke(
        "sweep",
        "lambda",
        str(tiny),
        "--values",
        "0.1",
        "--no-record",
        "-q",
        "--out",
        str(tmp_path / "n"),
        cwd=tmp_path,
    )
    assert r.exit_code == 0 and not (tmp_path / "n" / "lambda=0.1" / "run.mcap").exists()
