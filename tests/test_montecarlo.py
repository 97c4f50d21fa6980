"""Monte-Carlo sweeps: reproducible draws within the limits, their grid, bad input, the statistical report."""

import csv
import io
import math
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import invoke, urvel
from test_sweep import TINY

from urvel.analysis.study import load_study
from urvel.analysis.table import csv_text
from urvel.plan import build_plan
from urvel.robots.kinematics import Kinematics
from urvel.scenario import load
from urvel.sweeps.axes import Axis, with_keys
from urvel.sweeps.variants import plan_sweep, run_sweep

# test_sweep's scenario, cut to 0.4 s at dt = 0.02 (20 steps) and one target: cheap to run, and long
# enough for starts near t1 to reach it or not.
BASE = (
    textwrap.dedent(TINY).split("schedule:")[0].replace("dt: 0.01, duration: 1.2", "dt: 0.02, duration: 0.4")
)
BASE += "schedule:\n  - {at: 0.0, target: t1}\n"


def scenario(tmp_path: Path, sweep: str, extra: str = "") -> Path:
    path = tmp_path / "mc.yaml"
    path.write_text(
        textwrap.dedent(BASE) + extra + "sweep:\n" + textwrap.indent(textwrap.dedent(sweep), "  ")
    )
    return path


def grid(path: Path, out: Path, cwd: Path):
    """`urvel sweep grid` in-process, one process, no recordings, quiet."""
    return invoke("sweep", "grid", str(path), "--no-record", "-q", "--jobs", "1", "--out", str(out), cwd=cwd)


def read_csv(path: Path) -> list[dict]:
    with path.open() as f:
        return list(csv.DictReader(f))


def q0s(sweep) -> dict[str, list[float]]:
    return {v.label: list(v.plan.q0) for v in sweep.variants}


def test_grid_times_samples_with_short_unique_labels(tmp_path):
    """7 samples × 3 λ give 21 variants, labelled sample=0000…0006 × λ; a sample starts alike under every λ."""
    path = scenario(
        tmp_path, "samples: 7\nseed: 3\nsimulation.initial: uniform\ncontroller.lambda: [0.0, 0.01, 0.05]\n"
    )
    sweep = plan_sweep("grid", path)
    labels = [v.label for v in sweep.variants]
    assert len(labels) == 21 == len(set(labels))
    assert [a.name for a in sweep.axes] == ["sample", "lambda"]
    assert {v.values["sample"] for v in sweep.variants} == {f"{k:04d}" for k in range(7)}
    assert "sample=0006,lambda=0.01" in labels
    for k in range(7):
        starts = {tuple(v.plan.q0) for v in sweep.variants if v.values["sample"] == f"{k:04d}"}
        lams = sorted(v.plan.lam for v in sweep.variants if v.values["sample"] == f"{k:04d}")
        assert len(starts) == 1 and lams == [0.0, 0.01, 0.05]
    assert len({tuple(v.plan.q0) for v in sweep.variants}) == 7


def test_same_seed_same_draws_other_seed_other_draws_and_more_samples_extend(tmp_path):
    """A seed fixes the draws; another seed changes them; sample k is the same however many samples."""
    draw = "simulation.initial: uniform\n"
    a = q0s(plan_sweep("grid", scenario(tmp_path, f"samples: 5\nseed: 11\n{draw}")))
    b = q0s(plan_sweep("grid", scenario(tmp_path, f"samples: 5\nseed: 11\n{draw}")))
    c = q0s(plan_sweep("grid", scenario(tmp_path, f"samples: 5\nseed: 12\n{draw}")))
    d = q0s(plan_sweep("grid", scenario(tmp_path, f"samples: 9\nseed: 11\n{draw}")))
    assert a == b
    assert all(a[k] != c[k] for k in a)
    assert all(d[k] == a[k] for k in a) and len(d) == 9


def test_draws_follow_the_documented_formula_from_pcg64(tmp_path):
    """q = lo + u·(hi − lo), u from Generator(PCG64(seed)).random((samples, axes, joints)); wrist 3 in [−π, π]."""
    sweep = plan_sweep("grid", scenario(tmp_path, "samples: 4\nseed: 5\nsimulation.initial: uniform\n"))
    plan = sweep.variants[0].plan
    assert not np.isfinite(plan.q_upper[5])  # the UR3e's wrist 3 has no limit
    lo = np.where(np.isfinite(plan.q_lower), plan.q_lower, -math.pi)
    hi = np.where(np.isfinite(plan.q_upper), plan.q_upper, math.pi)
    u = np.random.Generator(np.random.PCG64(5)).random((4, 1, 6))
    for k, v in enumerate(sweep.variants):
        assert np.allclose(v.plan.q0, lo + u[k, 0] * (hi - lo), rtol=0, atol=1e-12)


def test_draws_lie_within_the_limits_and_around_their_centre(tmp_path):
    """Uniform draws stay inside the scenario's limits and fill them; `around` stays within ±r ∩ limits."""
    limits = "  joint_position_limits: {lower: [-1, -2, -1, -3, -2, -1], upper: [1, 0, 2, 0, 0.05, 1]}\n"
    text = BASE.replace("joint_velocity_limit: 0.7}", "joint_velocity_limit: 0.7,\n" + limits + "}")
    text = text.replace("initial: [0, -pi/2, pi/2, -pi/2, -pi/2, 0]", "initial: [0, -1, 1, -1, -1, 0]")
    text = text.replace("[0.3, -1.2, 1.5, -1.8, -1.5, 0.2]", "[0.3, -1.2, 1.5, -1.8, -1.5, 0.2]")
    text = text.replace("s2: [pi/3, 0, 0, -pi/2, 0, 0]", "s2: [0.5, -0.1, 0, -1.5, 0, 0]").replace(
        "  s1: [0, -pi/2, 0, -pi/2, 0, 0]\n", ""
    )
    path = tmp_path / "lim.yaml"
    path.write_text(text + "sweep:\n  samples: 300\n  simulation.initial: uniform\n")
    q = np.array([v.plan.q0 for v in plan_sweep("grid", path).variants])
    lower, upper = np.array([-1, -2, -1, -3, -2, -1.0]), np.array([1, 0, 2, 0, 0.05, 1.0])
    assert (q >= lower).all() and (q <= upper).all()
    assert ((q.max(0) - q.min(0)) > 0.9 * (upper - lower)).all()  # they fill the box
    path.write_text(
        text + "sweep:\n  samples: 300\n  simulation.initial: {uniform: {around: s2, radius: 0.2}}\n"
    )
    q = np.array([v.plan.q0 for v in plan_sweep("grid", path).variants])
    c = np.array([0.5, -0.1, 0, -1.5, 0, 0])
    lo, hi = np.maximum(c - 0.2, lower), np.minimum(c + 0.2, upper)  # joints 2 and 5 meet a limit
    assert (q >= lo).all() and (q <= hi).all()
    assert ((q.max(0) - q.min(0)) > 0.9 * (hi - lo)).all()


def test_a_drawn_target_is_the_pose_of_a_drawn_configuration(tmp_path):
    """`targets.t1: uniform` makes t1 a joints target within the limits; its goal pose is their FK."""
    sweep = plan_sweep("grid", scenario(tmp_path, "samples: 3\ntargets.t1: uniform\n"))
    poses = set()
    for v in sweep.variants:
        q = np.array(v.data["targets"]["t1"]["joints"])
        assert (q >= v.plan.q_lower).all() and (q <= v.plan.q_upper).all()
        assert np.allclose(v.plan.base_from_goal[0], Kinematics(v.plan.robot).pose(q))
        poses.add(tuple(np.round(v.plan.base_from_goal[0].ravel(), 9)))
    assert len(poses) == 3


def test_several_centres_are_a_grid_axis_drawn_from_the_same_numbers(tmp_path):
    """`around: [s1, s2]` adds an `around` axis; a sample sits at the same offset from either centre."""
    sweep = plan_sweep(
        "grid",
        scenario(tmp_path, "samples: 3\nsimulation.initial: {uniform: {around: [s1, s2], radius: 0.1}}\n"),
    )
    assert [a.name for a in sweep.axes] == ["sample", "around"]
    by = {v.label: v.plan.q0 for v in sweep.variants}
    s1, s2 = np.array([0, -np.pi / 2, 0, -np.pi / 2, 0, 0]), np.array([np.pi / 3, 0, 0, -np.pi / 2, 0, 0])
    for k in range(3):
        off1, off2 = by[f"sample={k:04d},around=s1"] - s1, by[f"sample={k:04d},around=s2"] - s2
        assert np.allclose(off1, off2) and (np.abs(off1) <= 0.1).all()


def test_folder_keys_are_the_shortest_unique_tail_of_each_path():
    """Keys are the last part of a path, longer only where two axes would clash or it is a list index."""
    paths = [
        "robot.model",
        "lambda",
        "tolerance.position",
        "controller.weights.position",
        "controller.weights.orientation.2",
    ]
    keys = [a.name for a in with_keys([Axis(p, p, (), ()) for p in paths])]
    assert keys == ["model", "lambda", "tolerance.position", "weights.position", "orientation.2"]


def test_text_values_keep_their_given_order_in_the_csv(tmp_path):
    """A robot.model sweep given as ur5,ur3e lists ur5 first in sweep.csv, also read back from the folder."""
    path = scenario(tmp_path, "robot.model: [ur5, ur3e]\n")
    out = tmp_path / "out"
    assert run_sweep(plan_sweep("grid", path), out, jobs=1, progress=False) is False
    rows = list(csv.DictReader(io.StringIO(csv_text(load_study(out)))))
    assert [row["variant"] for row in rows] == ["model=ur5", "model=ur3e"]
    path.write_text(path.read_text().replace("[ur5, ur3e]", "[ur3e, ur5]"))
    assert run_sweep(plan_sweep("grid", path), out, jobs=1, progress=False) is False
    rows = list(csv.DictReader(io.StringIO(csv_text(load_study(out)))))
    assert [row["model"] for row in rows] == ["ur3e", "ur5"]


def test_a_swept_value_the_schedule_sets_again_is_warned_about(tmp_path):
    """Sweeping λ while an event sets λ gives one warning line on stderr; without the event, none."""
    path = scenario(tmp_path, "controller.lambda: [0.0, 0.1]\n")
    assert plan_sweep("grid", path).warnings == ()
    text = path.read_text().replace(
        "  - {at: 0.0, target: t1}\n", "  - {at: 0.0, target: t1}\n  - {at: 0.2, lambda: 0.3}\n"
    )
    path.write_text(text)
    r = invoke("sweep", "grid", str(path), "--no-record", "-q", "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert r.exit_code == 0, r.output
    lines = [line for line in r.stderr.splitlines() if line.startswith("warning:")]
    assert lines == [f"warning: {path}: schedule.1.lambda: sets lambda at 0.2 s over the swept lambda: "
                     "the swept value holds only until then"]  # fmt: skip
    assert plan_sweep("lambda", path, "0.1").warnings == tuple(lines)


BAD = {
    "samples 0": ("samples: 0\nsimulation.initial: uniform\n", "sweep.samples: expected a whole number from 1 to 100000, got 0"),
    "samples -3": ("samples: -3\nsimulation.initial: uniform\n", "sweep.samples: expected a whole number from 1 to 100000, got -3"),
    "samples 2.5": ("samples: 2.5\nsimulation.initial: uniform\n", "sweep.samples: expected a whole number from 1 to 100000, got 2.5"),
    "samples true": ("samples: true\nsimulation.initial: uniform\n", "sweep.samples: expected a whole number from 1 to 100000, got True"),
    "seed -1": ("samples: 2\nseed: -1\nsimulation.initial: uniform\n", "sweep.seed: expected a whole number from 0 to 18446744073709551615, got -1"),
    "seed text": ("samples: 2\nseed: abc\nsimulation.initial: uniform\n", "sweep.seed: expected a whole number from 0 to 18446744073709551615, got 'abc'"),
    "uniform lambda": ("samples: 2\ncontroller.lambda: uniform\n", "sweep.controller.lambda: only simulation.initial or targets.NAME can be drawn at random (uniform)"),
    "unknown target": ("samples: 2\ntargets.t9: uniform\n", "sweep.targets.t9: no target 't9' to draw (known: t1)"),
    "no samples": ("simulation.initial: uniform\n", "sweep.simulation.initial: a random axis needs sweep.samples (how many draws)"),
    "nothing to draw": ("samples: 3\ncontroller.lambda: [0.1]\n", "sweep.samples: no axis to draw: give one as uniform"),
    "unknown centre": ("samples: 2\nsimulation.initial: {uniform: {around: s7, radius: 0.1}}\n", "sweep.simulation.initial.uniform.around: unknown configuration 's7' (known: t1, s1, s2)"),
    "centre length": ("samples: 2\nsimulation.initial: {uniform: {around: [0, 1], radius: 0.1}}\n", "sweep.simulation.initial.uniform.around: expected 6 joint angles, got 2"),
    "radius 0": ("samples: 2\nsimulation.initial: {uniform: {around: s1, radius: 0}}\n", "sweep.simulation.initial.uniform.radius: expected a radius in (0, 2π] rad, got 0"),
    "no radius": ("samples: 2\nsimulation.initial: {uniform: {around: s1}}\n", "sweep.simulation.initial.uniform.radius: missing: give both around and radius"),
    "odd key": ("samples: 2\nsimulation.initial: {uniform: {around: s1, radius: 1, shape: box}}\n", "sweep.simulation.initial.uniform.shape: unknown key"),
    "not a list": ("controller.lambda: 0.1\n", "sweep.controller.lambda: expected a list of values (or uniform), got 0.1"),
}  # fmt: skip


@pytest.mark.parametrize("section, message", BAD.values(), ids=BAD.keys())
def test_bad_random_sweep_input_is_one_line_exit_2_and_writes_nothing(tmp_path, section, message):
    """Bad samples, seeds, random axes or centres: exit 2, one `error: <file>: <key>: …` line, no folder."""
    path = scenario(tmp_path, section)
    out = tmp_path / "out"
    r = invoke("sweep", "grid", str(path), "--no-record", "--out", str(out), cwd=tmp_path)
    assert r.exit_code == 2, r.output
    lines = r.output.strip().splitlines()
    assert lines == [f"error: {path}: {message}"]
    assert not out.exists()


def test_a_random_axis_runs_only_as_a_grid(tmp_path):
    """`urvel sweep simulation.initial` on a random axis says to use grid (exit 2, one line)."""
    path = scenario(tmp_path, "samples: 2\nsimulation.initial: uniform\n")
    r = invoke("sweep", "simulation.initial", str(path), "--no-record", cwd=tmp_path)
    assert r.exit_code == 2 and r.output.strip() == (
        f"error: {path}: sweep.simulation.initial: a random axis: run it with `urvel sweep grid`"
    )


def test_urvel_run_accepts_a_scenario_with_a_random_sweep_section(tmp_path):
    """The sweep: section belongs to `urvel sweep`: `urvel run` of the same file runs the base scenario."""
    path = scenario(tmp_path, "samples: 2\nseed: 1\nsimulation.initial: uniform\n")
    scen, _ = load(path)
    assert build_plan(scen).n_steps == 20


def test_same_seed_gives_the_same_variants_on_1_and_3_workers(tmp_path):
    """The CLI as a process, --jobs 1 and --jobs 3: the same folders, drawn starts and sweep.csv."""
    path = scenario(
        tmp_path,
        "samples: 4\nseed: 7\nsimulation.initial: {uniform: {around: t1, radius: 0.3}}\ncontroller.lambda: [0.0, 0.1]\n",
    )
    procs = {
        jobs: urvel("sweep", "grid", str(path), "--no-record", "-q", "--jobs", str(jobs), "--out", str(tmp_path / f"j{jobs}"), cwd=tmp_path)
        for jobs in (1, 3)
    }  # fmt: skip
    for p in procs.values():
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
    names = [sorted(p.name for p in (tmp_path / f"j{j}").iterdir() if "=" in p.name) for j in (1, 3)]
    assert names[0] == names[1] and len(names[0]) == 8
    for name in names[0]:
        starts = [
            yaml.safe_load((tmp_path / f"j{j}" / name / "scenario.yaml").read_text())["simulation"]["initial"]
            for j in (1, 3)
        ]
        assert starts[0] == starts[1]
    assert (tmp_path / "j1" / "sweep.csv").read_text() == (tmp_path / "j3" / "sweep.csv").read_text()


def _md_rows(report: str, heading: str) -> list[list[str]]:
    """The body rows of the first table under ``## heading``."""
    section = report.split(f"## {heading}\n", 1)[1].split("\n## ", 1)[0]
    rows = [line.strip("|").split(" | ") for line in section.splitlines() if line.startswith("| ")]
    return [[c.strip() for c in row] for row in rows[1:]]


def _spread(x: list[float], spec: str) -> str:
    if not x:
        return "–"
    p10, p50, p90 = np.percentile(np.array(x), [10, 50, 90])
    return f"{p50:{spec}} ({p10:{spec}}–{p90:{spec}})"


def _wilson(k: int, n: int) -> tuple[float, float]:
    z = 1.96
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def test_the_statistical_report_matches_sweep_csv(tmp_path):
    """report.md's shares, times to reach and peak joint speeds per λ equal those recomputed from sweep.csv."""
    path = scenario(
        tmp_path,
        "samples: 12\nseed: 2\nsimulation.initial: {uniform: {around: t1, radius: 0.1}}\ncontroller.lambda: [0.0, 0.3]\n",
    )
    fast = (
        "controller: {lambda: 0.05, weights: {position: [5, 5, 5], orientation: [5, 5, 5]}}"  # some reach t1
    )
    path.write_text(
        path.read_text().replace("controller: {lambda: 0.05}", fast).replace("duration: 0.4", "duration: 1.0")
    )
    out = tmp_path / "out"
    r = grid(path, out, tmp_path)
    assert r.exit_code == 0, r.output
    rows = read_csv(out / "sweep.csv")
    assert len(rows) == 24
    report = (out / "report.md").read_text()
    shares = _md_rows(report, "Share that reached each target")
    times = _md_rows(report, "Time to reach each target [s]")
    speeds = _md_rows(report, "Peak joint speed and the other metrics")
    header = (
        report.split("## Peak joint speed and the other metrics\n", 1)[1].split("\n| ", 1)[1].split("\n")[0]
    )
    col = [c.strip() for c in header.strip("| ").split(" | ")].index("peak \\|qd\\| [rad/s]")
    counts = []
    for lam, share_row, time_row, speed_row in zip(["0", "0.3"], shares, times, speeds, strict=True):
        mine = [row for row in rows if row["lambda"] == lam]
        reached = [float(row["time_to_reach_s.1.t1"]) for row in mine if row["time_to_reach_s.1.t1"]]
        k, n = len(reached), len(mine)
        lo, hi = _wilson(k, n)
        assert share_row[:3] == [
            f"λ={lam}",
            "12",
            f"{100 * k / n:.1f} % ({k}/{n}; {100 * lo:.1f}–{100 * hi:.1f} %)",
        ]
        assert time_row == [f"λ={lam}", _spread(reached, ".2f")]
        assert speed_row[col] == _spread([float(row["max_joint_speed_rad_s"]) for row in mine], ".3f")
        counts.append(k)
    assert counts[0] != counts[1]  # the two λ differ, so the comparison above is not of two equal groups
    for name in ("success.png", "reach_times.png", "distributions.png"):
        assert (out / "figures" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
