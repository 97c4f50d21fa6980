"""`urvel check`: a singular start is warned; pose goals get inverse kinematics, σ_min at the best
solution and a dry run of the loop that ends where the real run ends; distances are from the shoulder."""

from __future__ import annotations

import json
import os
import textwrap
from pathlib import Path

import numpy as np
import pytest
from helpers import invoke, urvel

from urvel import check, control
from urvel.cli import load_plan
from urvel.robots import REGISTRY
from urvel.robots.kinematics import Kinematics

# The student's UR10e goal: an exact, well-conditioned solution exists, but the loop from the default
# start stalls near a singularity.
STUCK = """
name: stuck
robot: {model: ur10e}
simulation: {duration: 20.0}
targets:
  hard: {position: [0.5, -0.5, 0.8], rotation: {rpy: [90deg, 0, -45deg]}}
"""
FAR = """
name: far
robot: {model: ur3e}
simulation: {duration: 0.2}
targets:
  near: {position: [0.3, 0.1, 0.3], rotation: {rpy: [pi, 0, 0]}}
  far: {position: [0.9, 0.0, 0.4], rotation: {rpy: [pi, 0, 0]}}
"""


def write(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def run80(*args: str, cwd: Path) -> tuple[int, str, str]:
    """The CLI as a process, at 80 columns."""
    proc = urvel(*args, cwd=cwd, env={**os.environ, "COLUMNS": "80"})
    out, err = proc.communicate(timeout=300)
    return proc.returncode, out, err


@pytest.fixture(scope="module")
def stuck(tmp_path_factory):
    folder = tmp_path_factory.mktemp("stuck")
    plan = load_plan(write(folder, STUCK), [])
    kin = Kinematics(plan.robot)
    return folder, plan, kin, check.check_poses(plan, kin)


def test_ik_solution_is_exact_and_best_conditioned(stuck):
    """The reported solution puts tool0 on the goal to 1e-8, and its σ_min is that of J there."""
    _, plan, kin, poses = stuck
    pc = poses[0]
    assert pc.reachable and 0 < pc.solved <= pc.starts
    assert np.allclose(kin.pose(pc.best.q), plan.base_from_goal[0], atol=1e-8)
    assert pc.sigma_min == pytest.approx(float(control.sigma_min(kin.jacobian(pc.best.q))))
    assert pc.sigma_min > 0.1  # a well-conditioned branch exists, far from the one the loop finds


def test_ik_is_deterministic(stuck):
    """Two checks of the same plan give the same solution, bit for bit."""
    _, plan, kin, poses = stuck
    again = check.check_poses(plan, kin)
    assert np.array_equal(again[0].best.q, poses[0].best.q)


def test_dry_run_ends_where_the_real_loop_ends(stuck):
    """The dry run is the loop itself: with one target from t = 0, `urvel run` ends at the same errors."""
    folder, plan, _, poses = stuck
    dry = poses[0].dry_run
    assert dry.duration_s == pytest.approx(min(check.DRY_RUN_S, plan.n_steps * plan.dt_s))
    code = invoke("run", "s.yaml", "-q", "--no-mcap", "--no-rrd", "--out", "out", cwd=folder).exit_code
    assert code == 0
    summary = json.loads((folder / "out" / "summary.json").read_text())
    assert dry.position_error_m == pytest.approx(summary["final_position_error_m"], rel=1e-9)
    assert dry.orientation_error_rad == pytest.approx(summary["final_orientation_error_rad"], rel=1e-9)
    assert dry.reached_s is None and dry.position_error_m > plan.tolerance_m


def test_check_reports_the_stuck_pose_goal(stuck):
    """`urvel check` says the goal is reachable with its σ_min, and warns that the loop does not get there."""
    folder, _, _, poses = stuck
    code, out, _ = run80("check", "s.yaml", cwd=folder)
    assert code == 0, out
    text = " ".join(out.split())
    assert "reachable" in text and f"σ_min {poses[0].sigma_min:.3f}" in text
    assert "warning: hard: the loop from the initial configuration does not reach it" in text
    assert "an exact solution with σ_min" in text


def test_far_goal_is_unreachable_measured_from_the_shoulder(tmp_path):
    """A goal beyond the reach bound: its distance from the shoulder is printed and labelled, it is
    unreachable by IK, and the bound is called an upper bound beside the datasheet reach."""
    write(tmp_path, FAR)
    code, out, _ = run80("check", "s.yaml", cwd=tmp_path)
    assert code == 0, out
    dh = REGISTRY["ur3e"].dh
    distance_m = float(np.linalg.norm(np.array([0.9, 0.0, 0.4]) - [0.0, 0.0, dh.d1]))
    text = " ".join(out.split())
    assert (
        f"far: {distance_m:.3f} m from the shoulder, beyond the reach bound {dh.reach_bound_m:.3f} m" in text
    )
    assert "warning: far: no inverse-kinematics solution within the tolerances" in text
    assert "from shoulder: the distance of tool0 from (0, 0, d1)" in text
    assert "the sum of the link lengths (an upper bound; datasheet reach 0.500 m)" in text
    assert "near: no inverse-kinematics" not in text


def test_singular_initial_configuration_is_warned(tmp_path):
    """`--set simulation.initial=singular_1` (the arm straight up) earns a warning; the default start does not."""
    exercise = Path(__file__).resolve().parents[1] / "configs" / "exercise_5_4.yaml"
    code, out, _ = run80("check", str(exercise), "--set", "simulation.initial=singular_1", cwd=tmp_path)
    assert code == 0
    assert "warning: simulation.initial: σ_min =" in " ".join(out.split())
    code, out, _ = run80("check", str(exercise), cwd=tmp_path)
    assert code == 0 and "simulation.initial" not in out
