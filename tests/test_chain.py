"""The robot's kinematic chain (urvel.robots.chain), the one source of /tf, /tf_static and the .rrd's joint
transforms: its transforms compose to Pinocchio's forward kinematics, and its tree is the URDF's."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from robot_files import UR3E_URDF

from urvel.robots import REGISTRY, load_robot, load_urdf_robot
from urvel.robots.chain import Chain, chain_of
from urvel.robots.urdf_model import model_from_urdf
from urvel.robots.urdf_xml import parse_urdf
from urvel.rotations import homogeneous

# Unaligned revolute axes, a prismatic joint, rpy origins, a fixed joint and a <transmission>.
ODD_URDF = """<robot name="odd">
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


def _models() -> dict[str, tuple[pin.Model, str]]:
    """name → (model, its URDF text): DH-built, example-robot-data, UR's own UR3e URDF, the odd one."""
    out = {
        name: (load_robot(name).model, load_robot(name).urdf_text) for name in ("ur3e", "ur20", "ur5", "ur3")
    }
    robot = load_urdf_robot(UR3E_URDF)
    out["ur3e_ur_description"] = (robot.model, robot.urdf_text)
    out["odd"] = (model_from_urdf(ODD_URDF), ODD_URDF)
    return out


MODELS = _models()


def _root_from_links(chain: Chain, q: np.ndarray) -> dict[str, np.ndarray]:
    """root_from_link of every link, composing the chain's parent_from_child down from the root."""
    xyz, quat = chain.parent_from_child(q)
    parent_of = {j.child: (j.parent, homogeneous(xyz[0, i], quat[0, i])) for i, j in enumerate(chain.moving)}
    parent_of.update({j.child: (j.parent, homogeneous(*j.parent_from_child_at_zero())) for j in chain.fixed})
    out = {}
    for link in chain.links:
        T, frame = np.eye(4), link
        while frame != chain.root:
            frame, parent_from_frame = parent_of[frame]
            T = parent_from_frame @ T
        out[link] = T
    return out


@pytest.mark.parametrize("name", MODELS)
def test_chain_composes_to_pinocchio_forward_kinematics(name):
    """On random q, composing the chain from the root to every link gives Pinocchio's oMf of that link, to 1e-12."""
    model, _ = MODELS[name]
    data, chain = model.createData(), chain_of(model)
    rng = np.random.default_rng(1)
    for q in rng.uniform(-math.pi, math.pi, (30, model.nq)):
        pin.framesForwardKinematics(model, data, q)
        for link, T in _root_from_links(chain, q).items():
            expected = data.oMf[model.getFrameId(link, pin.FrameType.BODY)].homogeneous
            np.testing.assert_allclose(T, expected, atol=1e-12, err_msg=link)


@pytest.mark.parametrize("name", MODELS)
def test_chain_tree_is_the_urdf_tree(name):
    """The chain's links, root and joints (name, parent link, child link, moving or fixed) are the URDF's."""
    model, text = MODELS[name]
    chain = chain_of(model)
    doc = parse_urdf(text)
    assert set(chain.links) == set(doc.links) and chain.root == doc.root
    urdf = {
        el.get("name"): (
            el.find("parent").get("link"),
            el.find("child").get("link"),
            el.get("type") == "fixed",
        )
        for el in ET.fromstring(text).findall("joint")
    }
    ours = {j.name: (j.parent, j.child, j.kind == "fixed") for j in (*chain.moving, *chain.fixed)}
    assert ours == urdf
    assert [j.name for j in chain.moving] == list(model.names[1:])  # q's column order


@pytest.mark.parametrize("name", [n for n, e in REGISTRY.items() if e.source == "dh"])
def test_dh_model_frames_are_its_generated_urdf_frames(name):
    """A DH-built model has the frames Pinocchio's parser gives its generated URDF: names, types, parents."""
    robot = load_robot(name)

    def frames(model):
        return [(f.name, f.type, f.parentJoint, f.parentFrame) for f in model.frames]

    assert frames(robot.model) == frames(model_from_urdf(robot.urdf_text))


def test_each_q_column_moves_only_its_joint():
    """Changing q_i changes joint i's transform and no other; a 1-D q is one row."""
    chain = chain_of(MODELS["ur5"][0])
    q = np.random.default_rng(2).uniform(-3, 3, 6)
    xyz0, quat0 = chain.parent_from_child(q)
    for i in range(6):
        moved = q.copy()
        moved[i] += 0.5
        xyz, quat = chain.parent_from_child(moved[None])
        changed = np.flatnonzero(np.any(quat[0] != quat0[0], axis=1) | np.any(xyz[0] != xyz0[0], axis=1))
        assert changed.tolist() == [i]


def test_a_multi_dof_joint_is_refused():
    """A model with a spherical joint has no closed-form 1-DoF transform: chain_of refuses it by name."""
    model = pin.Model()
    root = model.addBodyFrame("base", 0, pin.SE3.Identity(), 0)
    joint = model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    model.addBodyFrame("link", joint, pin.SE3.Identity(), model.addJointFrame(joint, root))
    with pytest.raises(ValueError, match="'ball'.*not 1-DoF"):
        chain_of(model)


def test_frames_not_hanging_from_links_are_refused():
    """A joint frame that hangs from the universe instead of a link frame (no URDF layout): refused by name."""
    model = pin.Model()
    model.addBodyFrame("base", 0, pin.SE3.Identity(), 0)
    joint = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "pan")
    model.addBodyFrame("link", joint, pin.SE3.Identity(), model.addJointFrame(joint, 0))
    with pytest.raises(ValueError, match="joint 'pan' does not join two link frames"):
        chain_of(model)
