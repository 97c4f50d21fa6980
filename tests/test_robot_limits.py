"""The recordings carry the limits a run used; configurations outside them, bad frames, and κ at σ_min = 0."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from helpers import invoke
from robot_files import START, TARGET, robot_description, urdf_joints, write_scenario

from urvel.plan import build_plan
from urvel.robots import load_robot
from urvel.robots.kinematics import Kinematics
from urvel.rotations import matrix_from_rpy
from urvel.scenario import validate

rng = np.random.default_rng(8)


# --- the recorded robot description carries the run's limits ---------------------------------------------


SPEED_CASES = {
    "ur5": ("{model: ur5}", [math.pi] * 6),
    "ur5 override": ("{model: ur5, joint_velocity_limit: [0.5, 0.6, 0.7, 0.8, 0.9, 1.0]}", [0.5, 0.6, 0.7, 0.8, 0.9, 1.0]),
    "ur3": ("{model: ur3}", [math.pi] * 3 + [2 * math.pi] * 3),
}  # fmt: skip


@pytest.mark.parametrize("kind", list(SPEED_CASES))
def test_mcap_robot_description_carries_the_run_limits(tmp_path, kind):
    """/robot_description (read with rosbags) has the speeds and position limits the run used."""
    robot, speeds = SPEED_CASES[kind]
    write_scenario(tmp_path, robot, duration=0.01)
    result = invoke("run", "s.yaml", "-q", "--no-rrd", cwd=tmp_path)
    assert result.exit_code == 0, result.output
    joints = urdf_joints(robot_description(tmp_path / "recordings" / "t" / "run.mcap"))
    names = load_robot(kind.split()[0]).joint_names
    got = [float(joints[n].find("limit").get("velocity")) for n in names]
    np.testing.assert_allclose(got, speeds, rtol=0, atol=1e-4)
    assert got != [2.16, 2.16, 3.15, 3.2, 3.2, 3.2]  # not example-robot-data's own
    elbow = joints["elbow_joint"].find("limit")
    assert float(elbow.get("upper")) == pytest.approx(math.pi) == -float(elbow.get("lower"))
    wrist = joints["wrist_3_joint"]
    assert wrist.get("type") == ("continuous" if kind == "ur3" else "revolute")


# --- configurations outside the joint limits -------------------------------------------------------------

_T1 = f"targets: {TARGET}"
LIMIT_CASES = {
    "initial": (f"simulation: {{initial: [0, -pi/2, 3.7, -pi/2, -pi/2, 0]}}\n{_T1}",
                "simulation.initial: joint 3 (elbow_joint) = 3.700 rad is outside its limits [-3.142, 3.142]"),
    "target": ("targets: {t1: {joints: [0, 0, 0, 0, 7, 0]}}",
               "targets.t1.joints: joint 5 (wrist_2_joint) = 7.000 rad is outside its limits [-6.283, 6.283]"),
    "singular": (f"{_T1}\nsingular: {{s1: [0, -pi/2, -4, -pi/2, 0, 0]}}",
                 "singular.s1: joint 3 (elbow_joint) = -4.000 rad is outside its limits [-3.142, 3.142]"),
    "reset": (f"robot: {{model: ur5e}}\n{_T1}\ncontroller: {{reset_configuration: [0, 0, 0, 0, 0, 9]}}",
              "controller.reset_configuration: joint 6 (wrist_3_joint) = 9.000 rad is outside its limits [-6.283, 6.283]"),
    "scenario limits": ("robot: {joint_position_limits: {lower: [-1, -2, -1.5, -2, -2, -2], upper: [1, 2, 1.5, 2, 2, 2]}}\n"
                        f"simulation: {{initial: {START}}}\n{_T1}",
                        "simulation.initial: joint 3 (elbow_joint) = 1.571 rad is outside its limits [-1.500, 1.500]"),
}  # fmt: skip


@pytest.mark.parametrize("kind", list(LIMIT_CASES))
def test_configurations_outside_the_limits_are_refused(tmp_path, kind):
    """An initial, target, singular or reset configuration outside the limits: exit 2, one line, no folder."""
    body, what = LIMIT_CASES[kind]
    (tmp_path / "s.yaml").write_text(f"name: t\n{body}\n")
    result = invoke("run", "s.yaml", cwd=tmp_path)
    assert (result.exit_code, result.stderr) == (2, f"error: s.yaml: {what}\n")
    assert not (tmp_path / "recordings").exists()


# --- base and tool frames of a built-in model -----------------------------------------------------------


def test_builtin_model_honours_base_and_tool_frames():
    """robot.base_frame/tool_frame pick frames of a built-in model: wrist_3_link in base = base_link·Rz(π)."""
    data = {
        "robot": {"model": "ur5", "base_frame": "base", "tool_frame": "wrist_3_link"},
        "targets": {"t": {"joints": [0] * 6}},
    }
    plan = build_plan(validate(data, "t.yaml"))
    assert plan.robot.base_frame == "base" and plan.robot.tool_frame == "wrist_3_link"
    default, kin = Kinematics(load_robot("ur5")), Kinematics(plan.robot)
    origin = urdf_joints(plan.robot.urdf_text)["wrist_3_link-tool0_fixed_joint"].find("origin")
    tool0_in_wrist = np.eye(4)  # from the URDF text, not Pinocchio's model
    tool0_in_wrist[:3, :3] = matrix_from_rpy(*(float(v) for v in origin.get("rpy").split()))
    tool0_in_wrist[:3, 3] = [float(v) for v in origin.get("xyz").split()]
    base_from_base_link = np.diag([-1.0, -1.0, 1.0, 1.0])  # Rz(π)⁻¹
    for q in rng.uniform(-math.pi, math.pi, (20, 6)):
        expected = base_from_base_link @ default.pose(q) @ np.linalg.inv(tool0_in_wrist)
        np.testing.assert_allclose(kin.pose(q), expected, atol=1e-12)


@pytest.mark.parametrize(
    ("robot", "what"),
    [
        ("{model: ur3e, base_frame: shoulder_link}", "robot.base_frame: 'shoulder_link' moves with the joints; it must be fixed to the root"),
        ("{model: ur3e, tool_frame: flange}", "robot.tool_frame: unknown frame 'flange' (known: base_link, base_link-base_fixed_joint, base, "),
    ],
)  # fmt: skip
def test_builtin_model_refuses_bad_frames(tmp_path, robot, what):
    """A moving base frame or an unknown tool frame of a built-in model: exit 2, one line, no folder."""
    write_scenario(tmp_path, robot)
    result = invoke("run", "s.yaml", cwd=tmp_path)
    assert result.exit_code == 2 and result.stderr.startswith(f"error: s.yaml: {what}")
    assert result.stderr.count("\n") == 1 and not (tmp_path / "recordings").exists()


# --- κ at an exact singularity -------------------------------------------------------------------------

COAXIAL = """<?xml version="1.0"?>
<robot name="coaxial">
  <link name="base_link"/><link name="a"/><link name="b"/><link name="tool0"/>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="tip" type="fixed"><parent link="b"/><child link="tool0"/><origin xyz="0.3 0 0.1"/></joint>
</robot>
"""


def _rrd_scalars(path: Path, entity: str) -> np.ndarray:
    rows = []
    for chunk in rr.chunk.RrdReader(path).stream():
        if chunk.entity_path == entity and not chunk.is_static:
            b = chunk.to_record_batch()
            if "Scalars:scalars" in b.schema.names:
                rows += list(
                    zip(b.column("step").to_pylist(), b.column("Scalars:scalars").to_pylist(), strict=True)
                )
    return np.array([v for _, v in sorted(rows, key=lambda r: r[0])], dtype=float)


def test_kappa_at_an_exact_singularity(tmp_path):
    """σ_min = 0 exactly (two coaxial joints): the .rrd's κ line has a gap and its κ = ∞ flag is 1; summary: null."""
    (tmp_path / "arm.urdf").write_text(COAXIAL)
    (tmp_path / "s.yaml").write_text(
        "name: t\nrobot: {urdf: arm.urdf}\nsimulation: {dt: 0.01, duration: 0.05, initial: [0, 0]}\n"
        "targets: {t1: {joints: [0.2, 0.1]}}\n"
    )
    result = invoke("run", "s.yaml", "-q", "--no-mcap", cwd=tmp_path)
    assert result.exit_code == 0, result.output
    out = tmp_path / "recordings" / "t"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["min_sigma"] == 0.0 and summary["max_condition_number"] is None
    kappa, flags = _rrd_scalars(out / "run.rrd", "/kappa"), _rrd_scalars(out / "run.rrd", "/flags")
    assert len(kappa) == 5 and np.isnan(kappa).all()
    assert flags.shape == (5, 4) and (flags[:, 3] == 1.0).all()


def test_kappa_flag_is_zero_where_kappa_is_finite(tmp_path):
    """Away from σ_min = 0 the κ line is finite and the κ = ∞ flag stays 0."""
    write_scenario(tmp_path, "{model: ur3e}", duration=0.02)
    result = invoke("run", "s.yaml", "-q", "--no-mcap", cwd=tmp_path)
    assert result.exit_code == 0, result.output
    rrd = tmp_path / "recordings" / "t" / "run.rrd"
    kappa, flags = _rrd_scalars(rrd, "/kappa"), _rrd_scalars(rrd, "/flags")
    assert np.isfinite(kappa).all() and kappa.min() >= 1.0 and (flags[:, 3] == 0.0).all()
