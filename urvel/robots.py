"""The robot registry: the only builder of Pinocchio models.

Three sources (SPEC §3):
- ``ur3``, ``ur5``, ``ur10``: the example-robot-data URDFs, found from the installed distribution;
- ``ur3e`` … ``ur30``: built from Universal Robots' DH table as a chain of ``JointModelRZ``;
- any other arm: a URDF path with its base and tool frame names.

Every model follows ROS ``ur_description``: ``base_link`` is the root, ``base`` = base_link·Rz(π) is DH
frame 0 and ``tool0`` is DH frame 6, so ``base_link_from_tool0(q) = Rz(π)·DH(q)``.
"""

from __future__ import annotations

import importlib.metadata
import math
from dataclasses import dataclass
from functools import cache
from pathlib import Path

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
DH_ALPHA_RAD = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)


class UnknownRobot(ValueError):
    """A robot model name that is not in the registry."""


class FrameNotFound(ValueError):
    """A frame name that the model does not have."""


@dataclass(frozen=True)
class DH:
    """Standard DH lengths of a UR arm [m] (FACTS.md); a1 = a4 = a5 = a6 = d2 = d3 = 0."""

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


def _deg(*values: float) -> tuple[float, ...]:
    return tuple(math.radians(v) for v in values)


@dataclass(frozen=True)
class Entry:
    """One registry row: where a model comes from and its limits."""

    source: str  # "example-robot-data" or "dh"
    dh: DH
    velocity_limit_rad_s: tuple[float, ...]
    urdf_name: str | None = None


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
    ),
    "ur5": Entry(
        "example-robot-data",
        DH(0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823),
        _SPEED_UR5,
        "ur5_robot.urdf",
    ),
    "ur10": Entry(
        "example-robot-data",
        DH(0.1273, -0.612, -0.5723, 0.163941, 0.1157, 0.0922),
        _SPEED_UR10,
        "ur10_robot.urdf",
    ),
    "ur3e": Entry("dh", DH(0.15185, -0.24355, -0.2132, 0.13105, 0.08535, 0.0921), _SPEED_UR3),
    "ur5e": Entry("dh", DH(0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996), _SPEED_UR5),
    "ur10e": Entry("dh", DH(0.1807, -0.6127, -0.57155, 0.17415, 0.11985, 0.11655), _SPEED_UR10),
    "ur16e": Entry("dh", DH(0.1807, -0.4784, -0.36, 0.17415, 0.11985, 0.11655), _SPEED_UR10),
    "ur20": Entry("dh", DH(0.2363, -0.862, -0.7287, 0.201, 0.1593, 0.1543), _SPEED_UR20),
    "ur30": Entry("dh", DH(0.2363, -0.637, -0.5037, 0.201, 0.1593, 0.1543), _SPEED_UR20),
}

# ur_description: ±360° on every joint, the elbow ±180°.
_POSITION_LIMIT_RAD = (2 * math.pi, 2 * math.pi, math.pi, 2 * math.pi, 2 * math.pi, 2 * math.pi)


@dataclass(frozen=True)
class Robot:
    """A kinematic model ready for the control loop, with its frames and limits.

    Poses and Jacobians are taken in ``base_frame``; ``model``'s world equals it for every shipped arm.
    """

    name: str
    source: str
    model: pin.Model
    base_frame: str
    tool_frame: str
    base_frame_id: int
    tool_frame_id: int
    joint_names: tuple[str, ...]
    velocity_limit_rad_s: np.ndarray  # (nv,), the model's own speed limits
    position_lower_rad: np.ndarray  # (nq,)
    position_upper_rad: np.ndarray  # (nq,)
    urdf_path: Path | None  # the URDF on disk (meshes resolve from it); None for DH-built models
    dh: DH | None

    @property
    def nv(self) -> int:
        return self.model.nv

    @property
    def urdf_text(self) -> str:
        """The URDF of this model: the file it came from, or one generated from its DH table."""
        if self.urdf_path is not None:
            return self.urdf_path.read_text()
        from urvel.urdf import dh_urdf

        assert self.dh is not None
        return dh_urdf(self.name, self.dh, self.velocity_limit_rad_s, self.position_upper_rad)


def robot_names() -> list[str]:
    return list(REGISTRY)


@cache
def ur_description_dir() -> Path:
    """example-robot-data's ``ur_description`` folder, found from the installed distribution."""
    dist = importlib.metadata.distribution("example-robot-data")
    for f in dist.files or ():
        if f.name == "ur5_robot.urdf" and "ur_description" in f.parts:
            return Path(dist.locate_file(f)).parent.parent
    raise FileNotFoundError("example-robot-data is installed but has no ur_description/urdf/ur5_robot.urdf")


def package_share_dir() -> Path:
    """The ``share`` folder that ``package://example-robot-data/...`` URIs resolve against."""
    return ur_description_dir().parents[2]


def build_dh_model(dh: DH) -> pin.Model:
    """A Pinocchio chain of revolute-z joints from standard DH, rooted at base_link.

    Joint i turns about z of DH frame i−1; the placement after it is Tz(d)·Tx(a)·Rx(α) (standard DH).
    The first joint sits on ``base`` = base_link·Rz(π). Frames ``base_link``, ``base``, the ROS link
    names (at the DH frames) and ``tool0`` (DH frame 6) are added.
    """
    model = pin.Model()
    model.name = "ur"
    base_link_from_base = pin.SE3(pin.utils.rotate("z", math.pi), np.zeros(3))
    model.addFrame(pin.Frame("base_link", 0, 0, pin.SE3.Identity(), pin.FrameType.FIXED_JOINT))
    model.addFrame(pin.Frame("base", 0, 0, base_link_from_base, pin.FrameType.FIXED_JOINT))
    parent, placement = 0, base_link_from_base
    for i, (d, a, alpha) in enumerate(dh.rows()):
        upper = _POSITION_LIMIT_RAD[i]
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
        joint_frame = model.addJointFrame(parent, -1)
        model.addFrame(pin.Frame(LINK_NAMES[i], parent, joint_frame, pin.SE3.Identity(), pin.FrameType.BODY))
        placement = pin.SE3(pin.utils.rotate("x", alpha), np.array([a, 0.0, d]))  # Tz(d)·Tx(a)·Rx(α)
    model.addFrame(pin.Frame("tool0", parent, model.nframes - 1, placement, pin.FrameType.OP_FRAME))
    return model


def _frame_id(model: pin.Model, name: str, key: str) -> int:
    if not model.existFrame(name):
        known = ", ".join(f.name for f in model.frames if f.name != "universe")
        raise FrameNotFound(f"{key}: unknown frame {name!r} (known: {known})")
    return model.getFrameId(name)


def _finish(
    name: str,
    source: str,
    model: pin.Model,
    base_frame: str,
    tool_frame: str,
    urdf_path: Path | None,
    dh: DH | None,
    velocity_limit_rad_s: np.ndarray | None,
) -> Robot:
    base_id = _frame_id(model, base_frame, "robot.base_frame")
    tool_id = _frame_id(model, tool_frame, "robot.tool_frame")
    if model.nq != model.nv:
        raise ValueError(
            f"robot: {name}: continuous or multi-DoF joints are not supported (nq={model.nq}, nv={model.nv})"
        )
    if model.frames[base_id].parentJoint != 0:
        raise ValueError(
            f"robot.base_frame: {base_frame!r} moves with the joints; it must be fixed to the root"
        )
    if velocity_limit_rad_s is None:
        velocity_limit_rad_s = np.array(model.upperVelocityLimit, dtype=float)
    model.upperVelocityLimit = np.asarray(velocity_limit_rad_s, dtype=float).copy()
    model.lowerVelocityLimit = np.asarray(velocity_limit_rad_s, dtype=float).copy()
    joint_names = tuple(model.names[j] for j in range(1, model.njoints))
    return Robot(
        name=name,
        source=source,
        model=model,
        base_frame=base_frame,
        tool_frame=tool_frame,
        base_frame_id=base_id,
        tool_frame_id=tool_id,
        joint_names=joint_names,
        velocity_limit_rad_s=np.array(velocity_limit_rad_s, dtype=float),
        position_lower_rad=np.array(model.lowerPositionLimit, dtype=float),
        position_upper_rad=np.array(model.upperPositionLimit, dtype=float),
        urdf_path=urdf_path,
        dh=dh,
    )


@cache
def load_robot(name: str) -> Robot:
    """A registry model by name: ``ur3`` … ``ur30``. Raises UnknownRobot listing the known names."""
    entry = REGISTRY.get(name)
    if entry is None:
        raise UnknownRobot(f"unknown robot {name!r} (known: {', '.join(REGISTRY)})")
    speeds = np.array(entry.velocity_limit_rad_s)
    if entry.source == "dh":
        return _finish(name, "dh", build_dh_model(entry.dh), "base_link", "tool0", None, entry.dh, speeds)
    assert entry.urdf_name is not None
    path = ur_description_dir() / "urdf" / entry.urdf_name
    model = pin.buildModelFromUrdf(str(path))
    # The example-robot-data files carry wrong speeds (FACTS.md); the registry's are ur_description's.
    return _finish(name, entry.source, model, "base_link", "tool0", path, entry.dh, speeds)


def load_urdf_robot(path: Path, base_frame: str = "base_link", tool_frame: str = "tool0") -> Robot:
    """Any arm from a URDF file, with the named base and tool frames."""
    model = pin.buildModelFromUrdf(str(path))
    return _finish(path.stem, str(path), model, base_frame, tool_frame, path, None, None)
