"""The robot registry: DH-built models against URDFs and against an independent DH product."""

import math

import numpy as np
import pinocchio as pin
import pytest

from urvel.robots import JOINT_NAMES, REGISTRY, UnknownRobot, build_dh_model, load_robot, ur_description_dir
from urvel.robots.kinematics import Kinematics

rng = np.random.default_rng(11)


def dh_product(dh, q) -> np.ndarray:
    """Rz(π)·Π_i Rz(θ_i)·Tz(d_i)·Tx(a_i)·Rx(α_i), written out with plain 4×4 matrices."""

    def rz(t):
        c, s = math.cos(t), math.sin(t)
        return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])

    def rx(t):
        c, s = math.cos(t), math.sin(t)
        return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])

    def tr(x, z):
        T = np.eye(4)
        T[0, 3], T[2, 3] = x, z
        return T

    T = rz(math.pi)
    for theta, (d, a, alpha) in zip(q, dh.rows(), strict=True):
        T = T @ rz(theta) @ tr(0, d) @ tr(a, 0) @ rx(alpha)
    return T


def test_dh_builder_reproduces_ur5_urdf():
    """Built from UR5's CB3 DH table, the model gives the UR5 URDF's tool0 pose and Jacobian to 1e-9."""
    urdf = Kinematics(load_robot("ur5"))
    dh_robot = load_robot("ur5")
    model = build_dh_model(REGISTRY["ur5"].dh)
    data = model.createData()
    tool = model.getFrameId("tool0")
    for _ in range(200):
        q = rng.uniform(-np.pi, np.pi, size=6)
        J = pin.computeFrameJacobian(model, data, q, tool, pin.LOCAL_WORLD_ALIGNED)
        pose = pin.updateFramePlacement(model, data, tool).homogeneous
        assert np.abs(pose - urdf.pose(q)).max() < 1e-9
        assert np.abs(J - urdf.jacobian(q)).max() < 1e-9
    assert dh_robot.source == "example-robot-data"


@pytest.mark.parametrize("name", [n for n, e in REGISTRY.items() if e.source == "dh"])
def test_eseries_tool0_at_zero_matches_independent_dh(name):
    """Each e-series model's tool0 at q = 0 (and random q) equals Rz(π)·DH(q) computed independently."""
    kin = Kinematics(load_robot(name))
    dh = REGISTRY[name].dh
    assert np.abs(kin.pose(np.zeros(6)) - dh_product(dh, np.zeros(6))).max() < 1e-12
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, size=6)
        assert np.abs(kin.pose(q) - dh_product(dh, q)).max() < 1e-12


def test_ur3e_tool0_at_zero_matches_facts():
    """UR3e tool0 in base_link at q = 0 is (0.45675, 0.22315, 0.0665), as UR's DH table gives."""
    T = Kinematics(load_robot("ur3e")).pose(np.zeros(6))
    assert np.allclose(T[:3, 3], [0.45675, 0.22315, 0.0665], atol=1e-12)


def test_models_carry_ros_names_and_limits():
    """Joint names are ur_description's; speeds and position limits come from the registry."""
    for name in REGISTRY:
        robot = load_robot(name)
        assert robot.joint_names == JOINT_NAMES
        assert robot.model.existFrame("base_link") and robot.model.existFrame("tool0")
        assert np.allclose(robot.velocity_limit_rad_s, REGISTRY[name].velocity_limit_rad_s)
        assert robot.position_upper_rad[2] == pytest.approx(math.pi)
        assert robot.position_upper_rad[0] == pytest.approx(2 * math.pi)
    assert np.allclose(load_robot("ur3").velocity_limit_rad_s, np.radians([180, 180, 180, 360, 360, 360]))


def test_urdf_folder_found_from_installed_distribution():
    """The example-robot-data URDFs are located from the installed package, not a fixed path."""
    folder = ur_description_dir()
    assert (folder / "urdf" / "ur5_robot.urdf").is_file()
    assert "site-packages" in str(folder) or "dist-packages" in str(folder)


def test_unknown_robot_lists_known_models():
    """An unknown name raises UnknownRobot naming the known models."""
    with pytest.raises(UnknownRobot, match="ur3e"):
        load_robot("ur7")
