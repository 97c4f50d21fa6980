"""A bad URDF is refused before any output exists, and UR's own UR3e URDF (continuous wrist 3) runs."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from helpers import invoke, urvel
from robot_files import UR3E_URDF, robot_description, ur3e_text, urdf_joints, write_scenario

from urvel.plan import build_plan
from urvel.robots import load_robot, load_urdf_robot
from urvel.robots.kinematics import Kinematics
from urvel.robots.urdf_model import model_from_urdf
from urvel.scenario import validate
from urvel.simulate import run_arrays

rng = np.random.default_rng(7)


def _urdf_scenario(folder: Path, urdf_text: str) -> None:
    (folder / "arm.urdf").write_text(urdf_text)
    write_scenario(folder, "{urdf: arm.urdf}")


def _run_process(folder: Path) -> tuple[int, str]:
    proc = urvel("run", "s.yaml", "--no-rrd", cwd=folder)
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err


# --- a bad URDF: one line, exit 2, nothing written ------------------------------------------------------

DTD = (
    ur3e_text()
    .replace('<?xml version="1.0" ?>', '<?xml version="1.0" ?>\n<!DOCTYPE robot [<!ENTITY d1 "0.15185">]>')
    .replace('xyz="0 0 0.15185"', 'xyz="0 0 &d1;"')
)

PROCESS_CASES = {
    "dtd and entity": (DTD, "arm.urdf: line 2: <!DOCTYPE is not allowed (a URDF needs no DTD or entities)"),
    "malformed xml": (
        ur3e_text().replace("</robot>", ""),
        "arm.urdf: not well-formed XML: no element found: line 109, column 0",
    ),
    "nan origin": (
        ur3e_text().replace('xyz="-0.24355 0 0"', 'xyz="nan 0 0"'),
        "arm.urdf: joint 'elbow_joint': <origin> xyz='nan 0 0': expected 3 plain decimal number(s)",
    ),
    # passes our checks, fails in urdfdom: its C++ complaint becomes the message
    "urdfdom complaint": (
        ur3e_text().replace('<robot name="ur3e">', '<robot name="ur3e" version="2.0">'),
        "arm.urdf: Invalid 'version' specified; versions from 1.0 upto 1.2 are currently supported",
    ),
}  # fmt: skip


@pytest.mark.parametrize("kind", list(PROCESS_CASES))
def test_bad_urdf_is_one_line_exit_2_before_any_output(tmp_path, kind):
    """A DTD, bad XML, a NaN or what urdfdom refuses: exit 2, exactly one stderr line (no C++), no folder."""
    text, what = PROCESS_CASES[kind]
    _urdf_scenario(tmp_path, text)
    code, err = _run_process(tmp_path)
    assert (code, err) == (2, f"error: s.yaml: robot.urdf: {what}\n")
    assert not (tmp_path / "recordings").exists()


def _joint_edit(name: str, old: str, new: str) -> str:
    """The UR3e fixture with one edit inside the named joint's element."""
    text = ur3e_text()
    start = text.index(f'<joint name="{name}"')
    end = text.index("</joint>", start)
    assert old in text[start:end]
    return text[:start] + text[start:end].replace(old, new, 1) + text[end:]


TREE_CASES = {
    "inf origin": (_joint_edit("wrist_1_joint", 'xyz="-0.2132 0 0.13105"', 'xyz="1e999 0 0.13105"'),
                   "joint 'wrist_1_joint': <origin> xyz='1e999 0 0.13105': beyond ±1000"),
    "absurd origin": (_joint_edit("wrist_1_joint", 'xyz="-0.2132 0 0.13105"', 'xyz="-2132 0 0.13105"'),
                      "joint 'wrist_1_joint': <origin> xyz='-2132 0 0.13105': beyond ±1000"),
    "hex number": (_joint_edit("elbow_joint", 'rpy="0 0 0"', 'rpy="0x1p1 0 0"'),
                   "joint 'elbow_joint': <origin> rpy='0x1p1 0 0': expected 3 plain decimal number(s)"),
    "zero axis": (_joint_edit("elbow_joint", '<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>'),
                  "joint 'elbow_joint': <axis> xyz='0 0 0' is zero"),
    "lower above upper": (_joint_edit("elbow_joint", 'lower="-3.141592653589793"', 'lower="4"'),
                          "joint 'elbow_joint': <limit> lower=4 is above upper=3.14159"),
    "nan speed": (_joint_edit("elbow_joint", 'velocity="3.141592653589793"', 'velocity="NaN"'),
                  "joint 'elbow_joint': <limit> velocity='NaN': expected 1 plain decimal number(s)"),
    "no limit": (_joint_edit("elbow_joint", '<limit effort="28.0"', '<nolimit effort="28.0"'),
                 "joint 'elbow_joint': a revolute joint needs a <limit lower upper effort velocity>"),
    "unknown child": (_joint_edit("elbow_joint", '<child link="forearm_link"/>', '<child link="forearm"/>'),
                      "joint 'elbow_joint': its child 'forearm' is not a link of the URDF"),
    "two parents": (_joint_edit("elbow_joint", '<child link="forearm_link"/>', '<child link="wrist_1_link"/>'),
                    "joint 'wrist_1_joint': link 'wrist_1_link' is already the child of another joint"),
    "loop": (_joint_edit("base_joint", '<parent link="world"/>', '<parent link="tool0"/>'),
             "the joints form a loop through link 'base_link'"),
    "floating joint": (_joint_edit("elbow_joint", 'type="revolute"', 'type="floating"'),
                       "joint 'elbow_joint': type 'floating' is not supported (only revolute, continuous, prismatic and fixed)"),
    "mesh scale": (ur3e_text().replace('<link name="tool0"/>', '<link name="tool0"><visual><geometry><mesh filename="x.stl" scale="1 inf 1"/></geometry></visual></link>'),
                   "link 'tool0': <mesh> scale='1 inf 1': expected 3 plain decimal number(s)"),
}  # fmt: skip


@pytest.mark.parametrize("kind", list(TREE_CASES))
def test_bad_numbers_and_trees_are_refused(tmp_path, kind):
    """Non-finite or absurd numbers, a zero axis, a missing limit, a broken tree: exit 2, one line, no folder."""
    text, what = TREE_CASES[kind]
    _urdf_scenario(tmp_path, text)
    result = invoke("run", "s.yaml", cwd=tmp_path)
    assert (result.exit_code, result.stderr) == (2, f"error: s.yaml: robot.urdf: arm.urdf: {what}\n")
    assert not (tmp_path / "recordings").exists()


def test_loop_among_links_is_refused(tmp_path):
    """Links that are each other's parents (a loop beside the root) are refused as a loop."""
    text = ur3e_text().replace(
        "</robot>",
        '<link name="p"/><link name="r"/><joint name="pr" type="fixed"><parent link="p"/><child link="r"/></joint>'
        '<joint name="rp" type="fixed"><parent link="r"/><child link="p"/></joint></robot>',
    )
    _urdf_scenario(tmp_path, text)
    result = invoke("run", "s.yaml", cwd=tmp_path)
    assert result.exit_code == 2
    assert result.stderr.startswith(
        "error: s.yaml: robot.urdf: arm.urdf: the joints form a loop through link "
    )


# --- UR's own UR3e URDF: a continuous wrist 3 -----------------------------------------------------------


def test_ur_description_ur3e_runs_with_its_continuous_wrist(tmp_path):
    """UR's ur3e URDF (continuous wrist 3) runs: exit 0, every file, and /robot_description keeps it continuous."""
    (tmp_path / "arm.urdf").write_text(ur3e_text())
    write_scenario(tmp_path, "{urdf: arm.urdf}")
    result = invoke("run", "s.yaml", "-q", cwd=tmp_path)
    assert result.exit_code == 0, result.output
    out = tmp_path / "recordings" / "t"
    assert json.loads((out / "summary.json").read_text())["complete"] is True
    assert {p.name for p in out.iterdir()} >= {"run.mcap", "run.rrd", "series.npz", "scenario.yaml"}
    wrist = urdf_joints(robot_description(out / "run.mcap"))["wrist_3_joint"]
    assert wrist.get("type") == "continuous" and "lower" not in wrist.find("limit").attrib


def test_check_of_a_urdf_named_after_a_registry_model(tmp_path):
    """`urvel check` of a URDF file named ur3e.urdf prints its goals, exit 0: its reach needs no DH table."""
    (tmp_path / "ur3e.urdf").write_text(ur3e_text())
    write_scenario(tmp_path, "{urdf: ur3e.urdf}")
    result = invoke("check", "s.yaml", cwd=tmp_path)
    assert result.exit_code == 0 and result.exception is None, result.output
    assert "t1" in result.stdout


def test_ur_description_ur3e_matches_the_dh_model():
    """UR's ur3e URDF puts tool0 where the DH-built ur3e does, with the same Jacobian, to 1e-9 on random q."""
    urdf, dh = Kinematics(load_urdf_robot(UR3E_URDF)), Kinematics(load_robot("ur3e"))
    for q in rng.uniform(-2 * math.pi, 2 * math.pi, (200, 6)):
        assert np.abs(urdf.pose(q) - dh.pose(q)).max() < 1e-9
        assert np.abs(urdf.jacobian(q) - dh.jacobian(q)).max() < 1e-9


def test_continuous_joint_as_unbounded_revolute_matches_pinocchio_continuous():
    """The nq = nv model (wrist 3 revolute, ±inf) gives the pose and Jacobian of Pinocchio's (cos, sin) one."""
    text = ur3e_text()
    ours, native = model_from_urdf(text), pin.buildModelFromXML(text)
    assert (ours.nq, ours.nv, native.nq, native.nv) == (6, 6, 7, 6)
    assert ours.lowerPositionLimit[5] == -math.inf and ours.upperPositionLimit[5] == math.inf
    d_ours, d_native = ours.createData(), native.createData()
    tool = ours.getFrameId("tool0")
    for q in rng.uniform(-3 * math.pi, 3 * math.pi, (100, 6)):
        q_native = np.concatenate([q[:5], [math.cos(q[5]), math.sin(q[5])]])
        J = pin.computeFrameJacobian(ours, d_ours, q, tool, pin.LOCAL_WORLD_ALIGNED)
        J_native = pin.computeFrameJacobian(native, d_native, q_native, tool, pin.LOCAL_WORLD_ALIGNED)
        T = pin.updateFramePlacement(ours, d_ours, tool).homogeneous
        T_native = pin.updateFramePlacement(native, d_native, tool).homogeneous
        np.testing.assert_allclose(T, T_native, atol=1e-12)
        np.testing.assert_allclose(J, J_native, atol=1e-12)


@pytest.mark.parametrize("name", ["ur3", "ur3e"])
def test_ur3_wrist_3_is_unbounded(name):
    """UR3 and UR3e wrist 3 has ±inf position limits (the others stay finite) and is driven past 2π unclamped."""
    robot = load_robot(name)
    assert robot.position_lower_rad[5] == -math.inf and robot.position_upper_rad[5] == math.inf
    assert np.isfinite(robot.position_upper_rad[:5]).all()
    start, goal = [0, -1.2, 1.5, -1.8, -1.5, 6.2], [0, -1.2, 1.5, -1.8, -1.5, 7.0]
    plan = build_plan(
        validate(
            {
                "robot": {"model": name},
                "simulation": {"initial": start, "duration": 1.5},
                "targets": {"t": {"joints": goal}},
            },
            "t.yaml",
        )
    )
    (c,), _ = run_arrays([plan])
    assert c.q[:, 5].max() > 2 * math.pi + 0.2 and c.limit_hits.sum() == 0


def test_robots_command_shows_no_limit_as_none(tmp_path):
    """`urvel robots` prints an unlimited joint as "none", never inf."""
    result = invoke("robots", cwd=tmp_path)
    assert result.exit_code == 0 and "none" in result.stdout and "inf" not in result.stdout
