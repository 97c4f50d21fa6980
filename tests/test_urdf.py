"""The generated DH URDFs and the URDF kinematic tree used for /tf, checked against Pinocchio."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from urvel.recorders.links import (
    LinkTree,
    matrix_from_xyz_quat,
    parse_urdf,
    quat_xyzw_from_matrix,
    quat_xyzw_from_rpy,
)
from urvel.robots import JOINT_NAMES, REGISTRY, load_robot
from urvel.urdf_model import model_from_urdf

DH_MODELS = [name for name, entry in REGISTRY.items() if entry.source == "dh"]


def _random_q(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-math.pi, math.pi, (n, 6))


def _chain(tree: LinkTree, q_row: np.ndarray, joint_names, tip: str, root: str) -> np.ndarray:
    """root_from_tip by walking the tree's joints up from tip, composing 4x4 matrices."""
    xyz, quat = tree.joint_transforms(q_row[None], joint_names)
    parent_of = {
        j.child: (j.parent, matrix_from_xyz_quat(xyz[0, i], quat[0, i])) for i, j in enumerate(tree.moving)
    }
    parent_of.update({j.child: (j.parent, j.parent_from_child_at_zero) for j in tree.fixed})
    T, link = np.eye(4), tip
    while link != root:
        link, parent_from_link = parent_of[link]
        T = parent_from_link @ T
    return T


@pytest.mark.parametrize("name", DH_MODELS)
def test_dh_urdf_matches_dh_model(name):
    """Pinocchio's model of the generated URDF puts tool0 where the DH-built model does, to 1e-9, on random q."""
    robot = load_robot(name)
    model = model_from_urdf(robot.urdf_text)
    assert tuple(model.names[1:]) == JOINT_NAMES
    data, ref_data = model.createData(), robot.model.createData()
    tool, ref_tool = model.getFrameId("tool0"), robot.model.getFrameId("tool0")
    for q in _random_q(100):
        pin.framesForwardKinematics(model, data, q)
        pin.framesForwardKinematics(robot.model, ref_data, q)
        np.testing.assert_allclose(data.oMf[tool].homogeneous, ref_data.oMf[ref_tool].homogeneous, atol=1e-9)


@pytest.mark.parametrize("name", DH_MODELS)
def test_dh_urdf_carries_the_registry_limits(name):
    """The generated URDF's velocity and position limits are the registry model's (±inf: continuous)."""
    robot = load_robot(name)
    model = model_from_urdf(robot.urdf_text)
    np.testing.assert_allclose(model.upperVelocityLimit, robot.velocity_limit_rad_s, rtol=1e-15)
    np.testing.assert_allclose(model.upperPositionLimit, robot.position_upper_rad, rtol=1e-15)
    np.testing.assert_allclose(model.lowerPositionLimit, robot.position_lower_rad, rtol=1e-15)


def test_dh_urdf_base_is_base_link_rz_pi():
    """In the generated URDF, base = base_link·Rz(π) (ROS ur_description) and base_link is the root."""
    tree = parse_urdf(load_robot("ur3e").urdf_text)
    assert tree.root == "base_link"
    (joint,) = [j for j in tree.fixed if j.child == "base"]
    assert joint.parent == "base_link"
    np.testing.assert_allclose(
        joint.parent_from_child_at_zero[:3, :3], np.diag([-1.0, -1.0, 1.0]), atol=1e-15
    )


@pytest.mark.parametrize("name", ["ur5", "ur10", "ur3e", "ur20"])
def test_link_tree_chain_matches_pinocchio(name):
    """Composing the parsed URDF's joint transforms from base_link to tool0 gives Pinocchio's tool0 pose."""
    robot = load_robot(name)
    tree = parse_urdf(robot.urdf_text)
    data = robot.model.createData()
    tool = robot.model.getFrameId("tool0")
    for q in _random_q(50, seed=1):
        pin.framesForwardKinematics(robot.model, data, q)
        T = _chain(tree, q, robot.joint_names, "tool0", "base_link")
        np.testing.assert_allclose(T, data.oMf[tool].homogeneous, atol=1e-12)


_ODD_URDF = """<robot name="odd">
  <link name="a"/><link name="b"/><link name="c"/><link name="d"/>
  <joint name="j1" type="revolute">
    <parent link="a"/><child link="b"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.3 -1.1 2.5"/>
    <axis xyz="1 2 -0.5"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="prismatic">
    <parent link="b"/><child link="c"/>
    <origin xyz="0 0.4 0" rpy="-2.0 0.7 0.1"/>
    <axis xyz="0 -1 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j3" type="fixed">
    <parent link="c"/><child link="d"/>
    <origin xyz="0.05 0 0.1" rpy="3.0 0.2 -0.4"/>
  </joint>
  <transmission name="t"><joint name="j1"><hardwareInterface>x</hardwareInterface></joint></transmission>
</robot>"""


def test_link_tree_unaligned_axes_and_prismatic_match_pinocchio():
    """Unaligned revolute axes, a prismatic joint and rpy origins compose as Pinocchio's URDF parser says."""
    model = pin.buildModelFromXML(_ODD_URDF)
    data = model.createData()
    tree = parse_urdf(_ODD_URDF)
    assert tree.root == "a" and tree.moving_names == ("j1", "j2") and [j.name for j in tree.fixed] == ["j3"]
    frame = model.getFrameId("d")
    rng = np.random.default_rng(2)
    for q in rng.uniform(-2, 2, (50, 2)):
        pin.framesForwardKinematics(model, data, q)
        T = _chain(tree, q, ("j1", "j2"), "d", "a")
        np.testing.assert_allclose(T, data.oMf[frame].homogeneous, atol=1e-12)


def test_joint_transforms_follow_named_columns():
    """Columns of q are matched to joints by name, whatever their order."""
    tree = parse_urdf(load_robot("ur5").urdf_text)
    q = _random_q(5, seed=3)
    names = list(tree.moving_names)
    xyz, quat = tree.joint_transforms(q, names)
    xyz_r, quat_r = tree.joint_transforms(q[:, ::-1], names[::-1])
    np.testing.assert_array_equal(xyz, xyz_r)
    np.testing.assert_array_equal(quat, quat_r)


def test_quaternions_from_rpy_and_matrix_match_pinocchio():
    """rpy and matrix → quaternion agree with Pinocchio, rotations near π included."""
    rng = np.random.default_rng(4)
    axes = rng.normal(size=(500, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = np.concatenate([rng.uniform(0, math.pi, 400), math.pi - rng.uniform(0, 1e-6, 100)])
    Rs = np.array([pin.exp3(a * t) for a, t in zip(axes, angles, strict=True)])
    ref = np.array([pin.Quaternion(R).coeffs() for R in Rs])
    ref *= np.where(ref[:, 3:] < 0, -1.0, 1.0)
    ours = quat_xyzw_from_matrix(Rs)
    # Near θ = π, q and −q are both w ≈ 0: compare rotations, not signs.
    np.testing.assert_allclose(np.abs(np.sum(ours * ref, axis=1)), 1.0, atol=1e-12)
    for r, p, y in rng.uniform(-math.pi, math.pi, (100, 3)):
        x, yq, z, w = quat_xyzw_from_rpy(r, p, y)
        R = pin.Quaternion(w, x, yq, z).toRotationMatrix()
        np.testing.assert_allclose(R, pin.rpy.rpyToMatrix(r, p, y), atol=1e-12)
