"""The Pinocchio chain of a DH-built UR arm: revolute-z joints, ROS frame names.

``build_dh_model`` and ``urdf_text.dh_urdf`` give the same kinematics from the same table
(``registry.DH``): Pinocchio's model for the loop, a URDF for the recordings. The model's frames are
laid out as Pinocchio's URDF parser lays out those of the generated URDF (a BODY frame per link, a
FIXED_JOINT frame per fixed joint, each naming its parent frame), so ``urvel.robots.chain`` reads both kinds of
model the same way.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from urvel.robots.registry import BASE_JOINT, DH, JOINT_NAMES, LINK_NAMES, POSITION_LIMIT_RAD, TOOL_JOINT

__all__ = ["build_dh_model"]


def build_dh_model(dh: DH, position_upper_rad: tuple[float, ...] = POSITION_LIMIT_RAD) -> pin.Model:
    """A Pinocchio chain of revolute-z joints from standard DH, rooted at base_link.

    Joint i turns about z of DH frame i−1; the placement after it is Tz(d)·Tx(a)·Rx(α) (standard DH).
    The first joint sits on ``base`` = base_link·Rz(π). Frames ``base_link``, ``base``, the ROS link
    names (at the DH frames) and ``tool0`` (DH frame 6) are added, with the fixed joints between them. position_upper_rad: per joint [rad],
    the lower limits are their negatives; inf for a joint without limit.
    """
    model = pin.Model()
    model.name = "ur"
    base_link_from_base = pin.SE3(pin.utils.rotate("z", math.pi), np.zeros(3))
    link = model.addBodyFrame("base_link", 0, pin.SE3.Identity(), 0)
    link = _add_fixed(model, BASE_JOINT, "base", 0, link, base_link_from_base)
    parent, placement = 0, base_link_from_base
    for i, (d, a, alpha) in enumerate(dh.rows()):
        upper = position_upper_rad[i]
        parent = model.addJoint(
            parent,
            pin.JointModelRZ(),
            placement,
            JOINT_NAMES[i],
            np.zeros(1),  # max effort: kinematics only
            np.full(1, 10.0),  # overwritten by the registry speed limits (urvel.robots.load)
            np.full(1, -upper),
            np.full(1, upper),
        )
        joint_frame = model.addJointFrame(parent, link)
        link = model.addBodyFrame(LINK_NAMES[i], parent, pin.SE3.Identity(), joint_frame)
        placement = pin.SE3(pin.utils.rotate("x", alpha), np.array([a, 0.0, d]))  # Tz(d)·Tx(a)·Rx(α)
    _add_fixed(model, TOOL_JOINT, "tool0", parent, link, placement)
    return model


def _add_fixed(
    model: pin.Model, joint: str, child: str, parent_joint: int, parent_link: int, placement: pin.SE3
) -> int:
    """A fixed joint's frame and its child link's frame, both at ``placement`` in ``parent_joint``; the
    child's frame id."""
    frame = model.addFrame(pin.Frame(joint, parent_joint, parent_link, placement, pin.FrameType.FIXED_JOINT))
    return model.addBodyFrame(child, parent_joint, placement, frame)
