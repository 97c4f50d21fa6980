"""From checked URDF text to a Pinocchio model (``urvel.robots.urdf_text`` writes a run's limits back).

Pinocchio models a ``continuous`` joint with two configuration values (cos θ, sin θ), while the loop
treats q as nv angles. Such a joint is handed to Pinocchio as a ``revolute`` one (the same axis and
origin, so the same kinematics) and given unbounded position limits (±inf): then nq = nv, and the
loop's clamp ``min(max(q, lo), hi)`` leaves it alone.

urdfdom (Pinocchio's URDF parser, C++) writes its complaints to file descriptor 2. They are captured
while it parses and turned into the one-line error; a run's stderr never shows them.
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from contextlib import contextmanager

import pinocchio as pin

from urvel.errors import UrdfModelError
from urvel.robots.urdf_xml import safe_xml

__all__ = ["UrdfModelError", "as_revolute", "captured_fd2", "model_from_urdf"]


@contextmanager
def captured_fd2() -> Iterator[list[str]]:
    """Send file descriptor 2 to a temp file for the duration; the list receives what was written."""
    out: list[str] = []
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            out.append(tmp.read().decode("utf-8", "replace"))


def _first_complaint(stderr_text: str) -> str:
    """urdfdom's first 'Error:' message, without its 'at line N in file.cpp' trailer."""
    for line in stderr_text.splitlines():
        line = line.strip()
        if line.startswith("Error:"):
            return line.removeprefix("Error:").strip()
    return ""


def as_revolute(text: str) -> tuple[str, tuple[str, ...], tuple[str, ...]]:
    """The text with every continuous joint made revolute (as is if there are none), the names of
    those joints, and the names of the ones among them without a velocity limit."""
    root = safe_xml(text, comments=True)
    continuous = [el for el in root.findall("joint") if el.get("type") == "continuous"]
    if not continuous:
        return text, (), ()
    no_speed = []
    for el in continuous:
        el.set("type", "revolute")
        limit = el.find("limit")
        if limit is None:  # urdfdom requires one for a revolute joint
            limit = ET.SubElement(el, "limit", {"effort": "0", "velocity": "0"})
            no_speed.append(el.get("name", ""))
        limit.set("lower", "0")  # replaced by ±inf once the model is built
        limit.set("upper", "0")
    names = tuple(el.get("name", "") for el in continuous)
    return ET.tostring(root, encoding="unicode"), names, tuple(no_speed)


def model_from_urdf(text: str) -> pin.Model:
    """Pinocchio's model of checked URDF text, continuous joints as unbounded revolute ones (nq = nv).

    A continuous joint without a ``<limit>`` gets the velocity limit +inf, as Pinocchio gives it.
    """
    xml, unbounded, no_speed = as_revolute(text)
    with captured_fd2() as stderr:
        try:
            model = pin.buildModelFromXML(xml)
            failure = None
        except (ValueError, RuntimeError) as exc:
            model, failure = None, str(exc)
    if model is None:
        raise UrdfModelError(_first_complaint(stderr[0]) or failure or "Pinocchio cannot read it")
    lower, upper = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
    speed = model.upperVelocityLimit.copy()
    for name in unbounded:
        joint = model.joints[model.getJointId(name)]
        lower[joint.idx_q], upper[joint.idx_q] = -math.inf, math.inf
        if name in no_speed:
            speed[joint.idx_v] = math.inf
    model.lowerPositionLimit, model.upperPositionLimit = lower, upper
    model.upperVelocityLimit = model.lowerVelocityLimit = speed
    return model
