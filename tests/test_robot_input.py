"""Robot input: a bad URDF or an out-of-limits configuration is refused before any output exists, UR's own
URDF with a continuous wrist 3 runs, and the recordings carry the limits the run used."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import rerun as rr
from helpers import invoke, urvel
from rosbags.highlevel import AnyReader

from urvel.kinematics import Kinematics
from urvel.plan import build_plan
from urvel.recorders.links import parse_urdf
from urvel.robots import load_robot, load_urdf_robot
from urvel.scenario import validate
from urvel.simulate import run_arrays
from urvel.urdf_model import model_from_urdf

UR3E_URDF = Path(__file__).parent / "data" / "ur3e_ur_description.urdf"
START = "[0, -pi/2, pi/2, -pi/2, -pi/2, 0]"
TARGET = "{t1: {joints: [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]}}"
rng = np.random.default_rng(7)


def _scenario(folder: Path, robot: str, extra: str = "", duration: float = 0.2) -> None:
    (folder / "s.yaml").write_text(
        f"name: t\nrobot: {robot}\nsimulation: {{duration: {duration}, initial: {START}}}\n"
        f"targets: {TARGET}\n{extra}"
    )


def _urdf_scenario(folder: Path, urdf_text: str) -> None:
    (folder / "arm.urdf").write_text(urdf_text)
    _scenario(folder, "{urdf: arm.urdf}")


def _ur3e_text() -> str:
    return UR3E_URDF.read_text()


def _run_process(folder: Path) -> tuple[int, str]:
    proc = urvel("run", "s.yaml", "--no-rrd", cwd=folder)
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err


# --- a bad URDF: one line, exit 2, nothing written ------------------------------------------------------

DTD = (
    _ur3e_text()
    .replace('<?xml version="1.0" ?>', '<?xml version="1.0" ?>\n<!DOCTYPE robot [<!ENTITY d1 "0.15185">]>')
    .replace('xyz="0 0 0.15185"', 'xyz="0 0 &d1;"')
)

PROCESS_CASES = {
    "dtd and entity": (DTD, "arm.urdf: line 2: <!DOCTYPE is not allowed (a URDF needs no DTD or entities)"),
    "malformed xml": (
        _ur3e_text().replace("</robot>", ""),
        "arm.urdf: not well-formed XML: no element found: line 109, column 0",
    ),
    "nan origin": (
        _ur3e_text().replace('xyz="-0.24355 0 0"', 'xyz="nan 0 0"'),
        "arm.urdf: joint 'elbow_joint': <origin> xyz='nan 0 0': expected 3 plain decimal number(s)",
    ),
    # passes our checks, fails in urdfdom: its C++ complaint becomes the message
    "urdfdom complaint": (
        _ur3e_text().replace('<robot name="ur3e">', '<robot name="ur3e" version="2.0">'),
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
    text = _ur3e_text()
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
    "mesh scale": (_ur3e_text().replace('<link name="tool0"/>', '<link name="tool0"><visual><geometry><mesh filename="x.stl" scale="1 inf 1"/></geometry></visual></link>'),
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
    text = _ur3e_text().replace(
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
    (tmp_path / "arm.urdf").write_text(_ur3e_text())
    _scenario(tmp_path, "{urdf: arm.urdf}")
    result = invoke("run", "s.yaml", "-q", cwd=tmp_path)
    assert result.exit_code == 0, result.output
    out = tmp_path / "recordings" / "t"
    assert json.loads((out / "summary.json").read_text())["complete"] is True
    assert {p.name for p in out.iterdir()} >= {"run.mcap", "run.rrd", "series.npz", "scenario.yaml"}
    wrist = _joints(_robot_description(out / "run.mcap"))["wrist_3_joint"]
    assert wrist.get("type") == "continuous" and "lower" not in wrist.find("limit").attrib


def test_ur_description_ur3e_matches_the_dh_model():
    """UR's ur3e URDF puts tool0 where the DH-built ur3e does, with the same Jacobian, to 1e-9 on random q."""
    urdf, dh = Kinematics(load_urdf_robot(UR3E_URDF)), Kinematics(load_robot("ur3e"))
    for q in rng.uniform(-2 * math.pi, 2 * math.pi, (200, 6)):
        assert np.abs(urdf.pose(q) - dh.pose(q)).max() < 1e-9
        assert np.abs(urdf.jacobian(q) - dh.jacobian(q)).max() < 1e-9


def test_continuous_joint_as_unbounded_revolute_matches_pinocchio_continuous():
    """The nq = nv model (wrist 3 revolute, ±inf) gives the pose and Jacobian of Pinocchio's (cos, sin) one."""
    text = _ur3e_text()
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


# --- the recorded robot description carries the run's limits ---------------------------------------------


def _robot_description(mcap: Path) -> str:
    with AnyReader([mcap]) as reader:
        (conn,) = [c for c in reader.connections if c.topic == "/robot_description"]
        ((_, _, raw),) = list(reader.messages(connections=[conn]))
        return reader.deserialize(raw, conn.msgtype).data


def _joints(urdf_text: str) -> dict[str, ET.Element]:
    return {el.get("name"): el for el in ET.fromstring(urdf_text).findall("joint")}


SPEED_CASES = {
    "ur5": ("{model: ur5}", [math.pi] * 6),
    "ur5 override": ("{model: ur5, joint_velocity_limit: [0.5, 0.6, 0.7, 0.8, 0.9, 1.0]}", [0.5, 0.6, 0.7, 0.8, 0.9, 1.0]),
    "ur3": ("{model: ur3}", [math.pi] * 3 + [2 * math.pi] * 3),
}  # fmt: skip


@pytest.mark.parametrize("kind", list(SPEED_CASES))
def test_mcap_robot_description_carries_the_run_limits(tmp_path, kind):
    """/robot_description (read with rosbags) has the speeds and position limits the run used."""
    robot, speeds = SPEED_CASES[kind]
    _scenario(tmp_path, robot, duration=0.01)
    result = invoke("run", "s.yaml", "-q", "--no-rrd", cwd=tmp_path)
    assert result.exit_code == 0, result.output
    joints = _joints(_robot_description(tmp_path / "recordings" / "t" / "run.mcap"))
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
    (tip,) = [j for j in parse_urdf(plan.robot.urdf_text).fixed if j.child == "tool0"]
    tool0_in_wrist = tip.parent_from_child_at_zero  # from our own URDF parser, not Pinocchio
    base_from_base_link = np.diag([-1.0, -1.0, 1.0, 1.0])  # Rz(π)⁻¹
    for q in rng.uniform(-math.pi, math.pi, (20, 6)):
        expected = base_from_base_link @ default.pose(q) @ np.linalg.inv(tool0_in_wrist)
        np.testing.assert_allclose(kin.pose(q), expected, atol=1e-12)


@pytest.mark.parametrize(
    ("robot", "what"),
    [
        ("{model: ur3e, base_frame: shoulder_link}", "robot.base_frame: 'shoulder_link' moves with the joints; it must be fixed to the root"),
        ("{model: ur3e, tool_frame: flange}", "robot.tool_frame: unknown frame 'flange' (known: base_link, base, "),
    ],
)  # fmt: skip
def test_builtin_model_refuses_bad_frames(tmp_path, robot, what):
    """A moving base frame or an unknown tool frame of a built-in model: exit 2, one line, no folder."""
    _scenario(tmp_path, robot)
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
    _scenario(tmp_path, "{model: ur3e}", duration=0.02)
    result = invoke("run", "s.yaml", "-q", "--no-mcap", cwd=tmp_path)
    assert result.exit_code == 0, result.output
    rrd = tmp_path / "recordings" / "t" / "run.rrd"
    kappa, flags = _rrd_scalars(rrd, "/kappa"), _rrd_scalars(rrd, "/flags")
    assert np.isfinite(kappa).all() and kappa.min() >= 1.0 and (flags[:, 3] == 0.0).all()
