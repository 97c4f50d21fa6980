"""The generated DH URDFs, checked against the DH-built models, and urvel's reader of URDF XML."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from urvel.robots import JOINT_NAMES, REGISTRY, load_robot, ur_description_dir
from urvel.robots.chain import chain_of
from urvel.robots.urdf_model import model_from_urdf
from urvel.robots.urdf_xml import parse_urdf, safe_xml
from urvel.rotations import homogeneous

DH_MODELS = [name for name, entry in REGISTRY.items() if entry.source == "dh"]


def _random_q(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-math.pi, math.pi, (n, 6))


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
    text = load_robot("ur3e").urdf_text
    assert parse_urdf(text).root == "base_link"
    chain = chain_of(model_from_urdf(text))
    (joint,) = [j for j in chain.fixed if j.child == "base"]
    assert joint.parent == "base_link"
    T = homogeneous(*joint.parent_from_child_at_zero())
    np.testing.assert_allclose(T[:3, :3], np.diag([-1.0, -1.0, 1.0]), atol=1e-15)


def test_reader_lists_links_root_and_visuals():
    """The reader gives ur5's links in file order, its root, and a mesh visual per drawn link."""
    doc = parse_urdf((ur_description_dir() / "urdf" / "ur5_robot.urdf").read_text())
    assert doc.robot_name == "ur5" and doc.root == "world"
    assert doc.links[:2] == ("base_link", "shoulder_link") and "tool0" in doc.links
    meshes = {v.link for v in doc.visuals if v.kind == "mesh" and v.mesh.startswith("package://")}
    assert {"base_link", "shoulder_link", "upper_arm_link", "forearm_link", "wrist_3_link"} <= meshes
    cylinders = [v for v in parse_urdf(load_robot("ur3e").urdf_text).visuals if v.kind == "cylinder"]
    assert len(cylinders) >= 12 and all(v.mesh is None for v in cylinders)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('<!DOCTYPE r [<!ENTITY a "b">]><robot name="r"/>', "line 1: <!DOCTYPE is not allowed"),
        ('<robot name="r"><link name="a">', "not well-formed XML"),
    ],
)
def test_reader_refuses_dtd_and_bad_xml(text, message):
    """A DTD (so any entity) is refused before parsing, and XML that is not well formed is refused."""
    with pytest.raises(ValueError, match=message):
        safe_xml(text)


def test_reader_refuses_a_forest():
    """A URDF whose links form two trees has no single root: the reader refuses it."""
    with pytest.raises(ValueError, match="expected one root link"):
        parse_urdf('<robot name="r"><link name="a"/><link name="b"/></robot>')
