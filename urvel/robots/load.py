"""Robots ready for the control loop: a registry name or a URDF file, made into a Pinocchio model.

Every URDF is checked (``urdf_check``) before Pinocchio reads it (``urvel.robots.urdf_model``), so a
model here is always one our own URDF parser agrees with. Every model follows ROS ``ur_description``
(``urvel.robots.registry``): ``base_link_from_tool0(q) = Rz(π)·DH(q)``. A registry model gets the
registry's speed limits; a URDF file keeps its own.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np
import pinocchio as pin

from urvel.errors import FrameNotFound
from urvel.robots.dh import build_dh_model
from urvel.robots.registry import DH, lookup, position_limits_rad, ur_description_dir
from urvel.robots.urdf_check import check_urdf, read_urdf_text
from urvel.robots.urdf_model import model_from_urdf
from urvel.robots.urdf_text import dh_urdf
from urvel.robots.urdf_xml import parse_urdf

__all__ = ["Robot", "load_robot", "load_urdf_robot", "with_frames"]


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
    entry = lookup(name)
    speeds = np.array(entry.velocity_limit_rad_s)
    if entry.source == "dh":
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
