"""The UR arms as Universal Robots describe them: standard DH tables, ROS names, a Pinocchio chain.

``build_dh_model`` and ``urdf.dh_urdf`` give the same kinematics from the same table: Pinocchio's model
for the loop, a URDF for the recordings. The model's frames are laid out as Pinocchio's URDF parser lays
out those of the generated URDF (a BODY frame per link, a FIXED_JOINT frame per fixed joint, each naming
its parent frame), so ``urvel.chain`` reads both kinds of model the same way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

JOINT_NAMES = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
# ROS link names: the child link of each joint.
LINK_NAMES = (
    "shoulder_link",
    "upper_arm_link",
    "forearm_link",
    "wrist_1_link",
    "wrist_2_link",
    "wrist_3_link",
)
# The generated URDF's fixed joints: base_link → base, and wrist_3_link → tool0.
BASE_JOINT = "base_link-base_fixed_joint"
TOOL_JOINT = "wrist_3_link-tool0_fixed_joint"
DH_ALPHA_RAD = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)


@dataclass(frozen=True)
class DH:
    """Standard DH lengths of a UR arm [m] (Universal Robots' table); a1 = a4 = a5 = a6 = d2 = d3 = 0."""

    d1: float
    a2: float
    a3: float
    d4: float
    d5: float
    d6: float

    def rows(self) -> list[tuple[float, float, float]]:
        """(d, a, α) per joint, in chain order."""
        d = (self.d1, 0.0, 0.0, self.d4, self.d5, self.d6)
        a = (0.0, self.a2, self.a3, 0.0, 0.0, 0.0)
        return list(zip(d, a, DH_ALPHA_RAD, strict=True))


# ur_description: ±360° on every joint, the elbow ±180°.
POSITION_LIMIT_RAD = (2 * math.pi, 2 * math.pi, math.pi, 2 * math.pi, 2 * math.pi, 2 * math.pi)


def build_dh_model(dh: DH, position_upper_rad: tuple[float, ...] = POSITION_LIMIT_RAD) -> pin.Model:
    """A Pinocchio chain of revolute-z joints from standard DH, rooted at base_link.

    Joint i turns about z of DH frame i−1; the placement after it is Tz(d)·Tx(a)·Rx(α) (standard DH).
    The first joint sits on ``base`` = base_link·Rz(π). Link frames ``base_link``, ``base``, the ROS link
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
            np.full(1, 10.0),  # overwritten below by the registry speed limits
            np.full(1, -upper),
            np.full(1, upper),
        )
        joint_frame = model.addJointFrame(parent, link)
        link = model.addBodyFrame(LINK_NAMES[i], parent, pin.SE3.Identity(), joint_frame)
        placement = pin.SE3(pin.utils.rotate("x", alpha), np.array([a, 0.0, d]))  # Tz(d)·Tx(a)·Rx(α)
    _add_fixed(model, TOOL_JOINT, "tool0", parent, link, placement)
    return model


def _add_fixed(
    model: pin.Model, joint: str, child: str, parent_joint: int, parent_link: int, placement
) -> int:
    """A fixed joint's frame and its child link's frame, both at ``placement`` in ``parent_joint``; the
    child's frame id."""
    frame = model.addFrame(pin.Frame(joint, parent_joint, parent_link, placement, pin.FrameType.FIXED_JOINT))
    return model.addBodyFrame(child, parent_joint, placement, frame)
