"""The robot registry: every named arm, its DH table, speed and position limits, and where it comes from.

This is the one place to add a robot model. It imports only the standard library (no Pinocchio, no
numpy), so the scenario models can check a robot name and ``urvel schema`` stays fast; the models are
built on demand by ``urvel.robots.load``.

Two sources:
- ``ur3``, ``ur5``, ``ur10``: the example-robot-data URDFs, found from the installed distribution;
- ``ur3e`` … ``ur30``: built from Universal Robots' DH table as a chain of revolute-z joints.

Names follow ROS ``ur_description``: ``base_link`` is the root, ``base`` = base_link·Rz(π) is DH frame 0
and ``tool0`` is DH frame 6. As in ``ur_description``, the UR3 and UR3e wrist 3 turns without limit (a
continuous joint): its position limits are ±inf.
"""

from __future__ import annotations

import importlib.metadata
import math
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from urvel.errors import FrameNotFound, UnknownRobot

__all__ = [
    "DH",
    "BASE_JOINT",
    "DH_ALPHA_RAD",
    "TOOL_JOINT",
    "JOINT_NAMES",
    "LINK_NAMES",
    "POSITION_LIMIT_RAD",
    "REGISTRY",
    "Entry",
    "FrameNotFound",
    "UnknownRobot",
    "package_share_dir",
    "position_limits_rad",
    "robot_names",
    "ur_description_dir",
]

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
# ur_description: ±360° on every joint, the elbow ±180°.
POSITION_LIMIT_RAD = (2 * math.pi, 2 * math.pi, math.pi, 2 * math.pi, 2 * math.pi, 2 * math.pi)


@dataclass(frozen=True)
class DH:
    """Standard DH lengths of a UR arm [m] (Universal Robots' table); a1 = a4 = a5 = a6 = d2 = d3 = 0."""

    d1: float
    a2: float
    a3: float
    d4: float
    d5: float
    d6: float

    @property
    def reach_bound_m(self) -> float:
        """An upper bound on the tool0 distance from the shoulder (0, 0, d1): the summed link lengths [m]."""
        return abs(self.a2) + abs(self.a3) + self.d4 + self.d5 + self.d6

    def rows(self) -> list[tuple[float, float, float]]:
        """(d [m], a [m], α [rad]) per joint, in chain order."""
        d = (self.d1, 0.0, 0.0, self.d4, self.d5, self.d6)
        a = (0.0, self.a2, self.a3, 0.0, 0.0, 0.0)
        return list(zip(d, a, DH_ALPHA_RAD, strict=True))


def _deg(*values: float) -> tuple[float, ...]:
    return tuple(math.radians(v) for v in values)


@dataclass(frozen=True)
class Entry:
    """One registry row: where a model comes from and its limits."""

    source: str  # "example-robot-data" or "dh"
    dh: DH
    velocity_limit_rad_s: tuple[float, ...]
    urdf_name: str | None = None
    unlimited: tuple[int, ...] = ()  # joints (0-based) that turn without position limit (continuous)
    datasheet_reach_m: float | None = None  # the reach Universal Robots' datasheet gives


_SPEED_UR3 = _deg(180, 180, 180, 360, 360, 360)
_SPEED_UR5 = _deg(180, 180, 180, 180, 180, 180)
_SPEED_UR10 = _deg(120, 120, 180, 180, 180, 180)
_SPEED_UR20 = _deg(120, 120, 150, 210, 210, 210)

REGISTRY: dict[str, Entry] = {
    "ur3": Entry(
        "example-robot-data",
        DH(0.1519, -0.24365, -0.21325, 0.11235, 0.08535, 0.0819),
        _SPEED_UR3,
        "ur3_robot.urdf",
        unlimited=(5,),
        datasheet_reach_m=0.5,
    ),
    "ur5": Entry(
        "example-robot-data",
        DH(0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823),
        _SPEED_UR5,
        "ur5_robot.urdf",
        datasheet_reach_m=0.85,
    ),
    "ur10": Entry(
        "example-robot-data",
        DH(0.1273, -0.612, -0.5723, 0.163941, 0.1157, 0.0922),
        _SPEED_UR10,
        "ur10_robot.urdf",
        datasheet_reach_m=1.3,
    ),
    "ur3e": Entry(
        "dh",
        DH(0.15185, -0.24355, -0.2132, 0.13105, 0.08535, 0.0921),
        _SPEED_UR3,
        unlimited=(5,),
        datasheet_reach_m=0.5,
    ),
    "ur5e": Entry(
        "dh", DH(0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996), _SPEED_UR5, datasheet_reach_m=0.85
    ),
    "ur10e": Entry(
        "dh", DH(0.1807, -0.6127, -0.57155, 0.17415, 0.11985, 0.11655), _SPEED_UR10, datasheet_reach_m=1.3
    ),
    "ur16e": Entry(
        "dh", DH(0.1807, -0.4784, -0.36, 0.17415, 0.11985, 0.11655), _SPEED_UR10, datasheet_reach_m=0.9
    ),
    "ur20": Entry(
        "dh", DH(0.2363, -0.862, -0.7287, 0.201, 0.1593, 0.1543), _SPEED_UR20, datasheet_reach_m=1.75
    ),
    "ur30": Entry(
        "dh", DH(0.2363, -0.637, -0.5037, 0.201, 0.1593, 0.1543), _SPEED_UR20, datasheet_reach_m=1.3
    ),
}


def lookup(name: str) -> Entry:
    """The registry row of ``name``; UnknownRobot listing the known names."""
    found = REGISTRY.get(name)
    if found is None:
        raise UnknownRobot(f"unknown robot {name!r} (known: {', '.join(REGISTRY)})")
    return found


def position_limits_rad(entry: Entry) -> tuple[float, ...]:
    """A DH model's upper position limits [rad] (the lower are their negatives); inf for no limit."""
    return tuple(math.inf if i in entry.unlimited else v for i, v in enumerate(POSITION_LIMIT_RAD))


def robot_names() -> list[str]:
    return list(REGISTRY)


@cache
def ur_description_dir() -> Path:
    """example-robot-data's ``ur_description`` folder, found from the installed distribution."""
    dist = importlib.metadata.distribution("example-robot-data")
    for f in dist.files or ():
        if f.name == "ur5_robot.urdf" and "ur_description" in f.parts:
            return Path(str(dist.locate_file(f))).parent.parent
    raise FileNotFoundError("example-robot-data is installed but has no ur_description/urdf/ur5_robot.urdf")


def package_share_dir() -> Path:
    """The ``share`` folder that ``package://example-robot-data/...`` URIs resolve against."""
    return ur_description_dir().parents[2]
