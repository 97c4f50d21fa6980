"""The robot registry: every Robot is made here, from models that ``dh`` and ``urdf_model`` build.

Three sources:
- ``ur3``, ``ur5``, ``ur10``: the example-robot-data URDFs, found from the installed distribution;
- ``ur3e`` … ``ur30``: built from Universal Robots' DH table as a chain of ``JointModelRZ``;
- any other arm: a URDF path with its base and tool frame names.

Every URDF is checked (``urdf_check``) before Pinocchio reads it (``urdf_model``), so a model here is
always one our own URDF parser agrees with. Every model follows ROS ``ur_description``: ``base_link``
is the root, ``base`` = base_link·Rz(π) is DH frame 0 and ``tool0`` is DH frame 6, so
``base_link_from_tool0(q) = Rz(π)·DH(q)``. As in ``ur_description``, the UR3 and UR3e wrist 3 turns
without limit (a continuous joint): its position limits are ±inf.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import math
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np
import pinocchio as pin

from urvel.dh import DH, JOINT_NAMES, LINK_NAMES, POSITION_LIMIT_RAD, build_dh_model
from urvel.urdf_check import check_urdf, read_urdf_text
from urvel.urdf_model import model_from_urdf
from urvel.urdf_xml import parse_urdf


class UnknownRobot(ValueError):
    """A robot model name that is not in the registry."""


class FrameNotFound(ValueError):
    """A frame name that the model does not have."""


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
    "ur3e": Entry("dh", DH(0.15185, -0.24355, -0.2132, 0.13105, 0.08535, 0.0921), _SPEED_UR3, unlimited=(5,)),
    "ur5e": Entry("dh", DH(0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996), _SPEED_UR5),
    "ur10e": Entry("dh", DH(0.1807, -0.6127, -0.57155, 0.17415, 0.11985, 0.11655), _SPEED_UR10),
    "ur16e": Entry("dh", DH(0.1807, -0.4784, -0.36, 0.17415, 0.11985, 0.11655), _SPEED_UR10),
    "ur20": Entry("dh", DH(0.2363, -0.862, -0.7287, 0.201, 0.1593, 0.1543), _SPEED_UR20),
    "ur30": Entry("dh", DH(0.2363, -0.637, -0.5037, 0.201, 0.1593, 0.1543), _SPEED_UR20),
}

__all__ = ["DH", "JOINT_NAMES", "LINK_NAMES", "REGISTRY", "Robot", "build_dh_model", "load_robot"]


def position_limits_rad(entry: Entry) -> tuple[float, ...]:
    """A DH model's upper position limits [rad] (the lower are their negatives); inf for no limit."""
    return tuple(math.inf if i in entry.unlimited else v for i, v in enumerate(POSITION_LIMIT_RAD))


@dataclass(frozen=True)
class Robot:
    """A kinematic model ready for the control loop, with its frames and limits.

    Poses and Jacobians are taken in ``base_frame`` (a URDF link fixed to the root); ``model``'s world
    equals base_link for every shipped arm. Position limits are ±inf for a joint without any.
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
    urdf_text: str  # the checked text the model was built from, or the one generated from its DH table
    dh: DH | None

    @property
    def nv(self) -> int:
        return self.model.nv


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


def _frame_id(model: pin.Model, name: str, key: str) -> int:
    if not model.existFrame(name):
        known = ", ".join(f.name for f in model.frames if f.name != "universe")
        raise FrameNotFound(f"{key}: unknown frame {name!r} (known: {known})")
    return model.getFrameId(name)


@dataclass(frozen=True)
class _Source:
    """Where a model came from: its URDF text (checked), the file if any, and its DH table if any."""

    name: str
    source: str
    urdf_text: str
    urdf_path: Path | None = None
    dh: DH | None = None


def _finish(
    src: _Source,
    model: pin.Model,
    velocity_limit_rad_s: np.ndarray | None,
    unlimited: tuple[int, ...] = (),
    frames: tuple[str, str] = ("base_link", "tool0"),
) -> Robot:
    """A Robot with the given speeds (default: the URDF's), unlimited joints and (base, tool) frames."""
    if model.nq != model.nv:
        raise ValueError(
            f"robot: {src.name}: multi-DoF joints are not supported (nq={model.nq}, nv={model.nv})"
        )
    if velocity_limit_rad_s is None:
        velocity_limit_rad_s = np.array(model.upperVelocityLimit, dtype=float)
    model.upperVelocityLimit = np.asarray(velocity_limit_rad_s, dtype=float).copy()
    model.lowerVelocityLimit = np.asarray(velocity_limit_rad_s, dtype=float).copy()
    if unlimited:
        lower, upper = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
        lower[list(unlimited)], upper[list(unlimited)] = -math.inf, math.inf
        model.lowerPositionLimit, model.upperPositionLimit = lower, upper
    robot = Robot(
        name=src.name,
        source=src.source,
        model=model,
        base_frame="",
        tool_frame="",
        base_frame_id=-1,
        tool_frame_id=-1,
        joint_names=tuple(model.names[j] for j in range(1, model.njoints)),
        velocity_limit_rad_s=np.array(velocity_limit_rad_s, dtype=float),
        position_lower_rad=np.array(model.lowerPositionLimit, dtype=float),
        position_upper_rad=np.array(model.upperPositionLimit, dtype=float),
        urdf_path=src.urdf_path,
        urdf_text=src.urdf_text,
        dh=src.dh,
    )
    return with_frames(robot, *frames)


def with_frames(robot: Robot, base_frame: str, tool_frame: str) -> Robot:
    """The same robot with poses of ``tool_frame`` (any frame) taken in ``base_frame``.

    The base must be a link of the URDF (the recordings hang the goals off it) fixed to the root.
    Raises FrameNotFound (an unknown name) or ValueError (a base that moves or is not a link).
    """
    model = robot.model
    base_id = _frame_id(model, base_frame, "robot.base_frame")
    tool_id = _frame_id(model, tool_frame, "robot.tool_frame")
    if model.frames[base_id].parentJoint != 0:
        raise ValueError(
            f"robot.base_frame: {base_frame!r} moves with the joints; it must be fixed to the root"
        )
    links = parse_urdf(robot.urdf_text).links
    if base_frame not in links:
        raise ValueError(
            f"robot.base_frame: {base_frame!r} is not a link of the URDF (links: {', '.join(links)})"
        )
    return dataclasses.replace(
        robot, base_frame=base_frame, tool_frame=tool_frame, base_frame_id=base_id, tool_frame_id=tool_id
    )


@cache
def _registry_robot(name: str) -> Robot:
    entry = REGISTRY.get(name)
    if entry is None:
        raise UnknownRobot(f"unknown robot {name!r} (known: {', '.join(REGISTRY)})")
    speeds = np.array(entry.velocity_limit_rad_s)
    if entry.source == "dh":
        from urvel.urdf import dh_urdf

        upper = position_limits_rad(entry)
        text = dh_urdf(name, entry.dh, speeds, upper)
        check_urdf(text)
        return _finish(_Source(name, "dh", text, dh=entry.dh), build_dh_model(entry.dh, upper), speeds)
    assert entry.urdf_name is not None
    path = ur_description_dir() / "urdf" / entry.urdf_name
    text = read_urdf_text(path)
    check_urdf(text)
    # The example-robot-data files carry wrong speeds; the registry's are ur_description's.
    src = _Source(name, entry.source, text, path, entry.dh)
    return _finish(src, model_from_urdf(text), speeds, entry.unlimited)


@cache
def load_robot(name: str, base_frame: str = "base_link", tool_frame: str = "tool0") -> Robot:
    """A registry model by name (``ur3`` … ``ur30``), optionally with other base and tool frames.

    Raises UnknownRobot listing the known names, FrameNotFound or ValueError for bad frames.
    """
    robot = _registry_robot(name)
    if (base_frame, tool_frame) == (robot.base_frame, robot.tool_frame):
        return robot
    return with_frames(robot, base_frame, tool_frame)


def load_urdf_robot(path: Path, base_frame: str = "base_link", tool_frame: str = "tool0") -> Robot:
    """Any arm from a URDF file, with the named base and tool frames.

    The file is read once and checked before Pinocchio parses that same text. Raises UrdfError and
    UrdfModelError (bad URDF), FrameNotFound or ValueError (bad frames).
    """
    text = read_urdf_text(path)
    check_urdf(text)
    src = _Source(path.stem, str(path), text, path)
    return _finish(src, model_from_urdf(text), None, frames=(base_frame, tool_frame))
