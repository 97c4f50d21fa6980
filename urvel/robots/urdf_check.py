"""Validate a URDF before anything is built from it: the XML, every number, and the link tree.

A URDF reaches Pinocchio (urdfdom, C++) and urvel's XML reader (``urdf_xml``) only after this
check, so that a bad file is one line of input error at plan building, never a C++ message on stderr
or a failure mid-run. What is refused:

- a DTD or entity (``<!DOCTYPE``, ``<!ENTITY``), and XML that is not well formed;
- numbers that are not plain decimals (``nan``, ``inf``, ``1_0``, hex), or that are absurd: lengths and
  limits beyond ``MAX_ABS``, a zero axis, lower > upper, negative speeds, efforts or sizes;
- joints of a type urvel does not simulate, a revolute or prismatic joint without its ``<limit>``;
- a tree that is not one: duplicate or empty names, a joint naming a link that does not exist, a link
  with two parents, no root or several, a loop, a mimic of an unknown joint, no moving joint at all.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

from urvel.robots.urdf_xml import MOVING_TYPES, UrdfDocument, parse_urdf, safe_xml

MAX_ABS = 1.0e3  # [m], [rad], [rad/s], [m/s]: far beyond any arm, small enough for exact arithmetic
MAX_ABS_DYNAMICS = 1.0e9  # efforts, masses and inertias: urvel does not use them, but they must be numbers
# A joint's other numbers (urvel does not use them; urdfdom must still read them).
_OPTIONAL_NUMBERS = {
    "dynamics": ("damping", "friction"),
    "safety_controller": ("soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity"),
    "calibration": ("rising", "falling", "reference_position"),
}
_DECIMAL = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")


class UrdfError(ValueError):
    """A URDF that urvel refuses: the message says where and what."""


def read_urdf_text(path: Path) -> str:
    """The text of a URDF file (UTF-8); UrdfError if it cannot be read."""
    try:
        return path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UrdfError(f"not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise UrdfError(f"cannot read: {exc.strerror or exc}") from None


def check_urdf(text: str) -> UrdfDocument:
    """Check URDF text (see the module docstring) and return what urvel reads from its XML; raise
    UrdfError naming the fault."""
    try:
        robot = safe_xml(text)
    except ValueError as exc:
        raise UrdfError(str(exc)) from None
    if robot.tag != "robot":
        raise UrdfError(f"the root element is <{robot.tag}>, not <robot>")
    if not robot.get("name", "").strip():
        raise UrdfError("<robot> has no name")
    links = _names(robot.findall("link"), "link")
    if not links:
        raise UrdfError("no <link>: not a URDF (a xacro file must be expanded first)")
    joints = robot.findall("joint")
    joint_names = _names(joints, "joint")
    for link in robot.findall("link"):
        _check_link(link)
    parent_of: dict[str, str] = {}
    for el in joints:
        _check_joint(el, links, joint_names, parent_of)
    _check_tree(links, parent_of)
    if not any(el.get("type") in MOVING_TYPES for el in joints):
        raise UrdfError("no moving joint: nothing to control")
    try:
        return parse_urdf(text)
    except ValueError as exc:  # the reader must agree with the checks above
        raise UrdfError(str(exc)) from None


def _names(elements: list[ET.Element], kind: str) -> set[str]:
    names: set[str] = set()
    for el in elements:
        name = el.get("name", "")
        if not name.strip():
            raise UrdfError(f"a <{kind}> has no name")
        if name in names:
            raise UrdfError(f"{kind} {name!r} is defined twice")
        names.add(name)
    return names


def _numbers(
    el: ET.Element, attr: str, where: str, count: int, default: str | None = None, bound: float = MAX_ABS
) -> list[float]:
    """``count`` plain decimal numbers from an attribute, each finite and within ±bound."""
    text = el.get(attr, default)
    if text is None:
        raise UrdfError(f"{where}: <{el.tag}> needs {attr}=")
    parts = text.split()
    if len(parts) != count or not all(_DECIMAL.fullmatch(p) for p in parts):
        raise UrdfError(f"{where}: <{el.tag}> {attr}={text!r}: expected {count} plain decimal number(s)")
    values = [float(p) for p in parts]
    if any(not abs(v) <= bound for v in values):  # also catches 1e999, which float() makes inf
        raise UrdfError(f"{where}: <{el.tag}> {attr}={text!r}: beyond ±{bound:g}")
    return values


def _non_negative(el: ET.Element, attr: str, where: str, bound: float = MAX_ABS) -> float:
    (value,) = _numbers(el, attr, where, 1, None, bound)
    if value < 0:
        raise UrdfError(f"{where}: <{el.tag}> {attr}={el.get(attr)!r} is negative")
    return value


def _check_origin(parent: ET.Element, where: str) -> None:
    origin = parent.find("origin")
    if origin is not None:
        _numbers(origin, "xyz", where, 3, "0 0 0")
        _numbers(origin, "rpy", where, 3, "0 0 0")


def _check_link(link: ET.Element) -> None:
    where = f"link {link.get('name')!r}"
    for part in (*link.findall("visual"), *link.findall("collision")):
        _check_origin(part, where)
        geometry = part.find("geometry")
        for shape in list(geometry) if geometry is not None else ():
            if shape.tag == "mesh":
                _numbers(shape, "scale", where, 3, "1 1 1")
            elif shape.tag == "box":
                for v in _numbers(shape, "size", where, 3):
                    if v < 0:
                        raise UrdfError(f"{where}: <box> size={shape.get('size')!r} is negative")
            elif shape.tag in ("cylinder", "sphere", "capsule"):
                _non_negative(shape, "radius", where)
                if shape.tag != "sphere":
                    _non_negative(shape, "length", where)
        material = part.find("material")
        color = material.find("color") if material is not None else None
        if color is not None:
            _numbers(color, "rgba", where, 4)
    inertial = link.find("inertial")
    if inertial is not None:
        _check_origin(inertial, where)
        mass = inertial.find("mass")
        if mass is not None:
            _non_negative(mass, "value", where, MAX_ABS_DYNAMICS)
        inertia = inertial.find("inertia")
        if inertia is not None:
            for attr in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
                _numbers(inertia, attr, where, 1, "0", MAX_ABS_DYNAMICS)


def _check_joint(el: ET.Element, links: set[str], joints: set[str], parent_of: dict[str, str]) -> None:
    name, kind = el.get("name"), el.get("type", "")
    where = f"joint {name!r}"
    if kind not in (*MOVING_TYPES, "fixed"):
        raise UrdfError(f"{where}: type {kind!r} is not supported (only {', '.join(MOVING_TYPES)} and fixed)")
    ends = []
    for tag in ("parent", "child"):
        end = el.find(tag)
        link = end.get("link") if end is not None else None
        if link is None:
            raise UrdfError(f"{where}: needs a <{tag} link=...>")
        if link not in links:
            raise UrdfError(f"{where}: its {tag} {link!r} is not a link of the URDF")
        ends.append(link)
    parent, child = ends
    if parent == child:
        raise UrdfError(f"{where}: the parent and the child are the same link {child!r}")
    if child in parent_of:
        raise UrdfError(f"{where}: link {child!r} is already the child of another joint")
    parent_of[child] = parent
    _check_origin(el, where)
    if kind == "fixed":
        return
    axis = el.find("axis")
    if axis is not None and not any(_numbers(axis, "xyz", where, 3, "1 0 0")):
        raise UrdfError(f"{where}: <axis> xyz={axis.get('xyz')!r} is zero")
    limit = el.find("limit")
    if limit is None and kind != "continuous":
        raise UrdfError(f"{where}: a {kind} joint needs a <limit lower upper effort velocity>")
    if limit is not None:
        _non_negative(limit, "effort", where, MAX_ABS_DYNAMICS)
        _non_negative(limit, "velocity", where)
        (lower,) = _numbers(limit, "lower", where, 1, "0")
        (upper,) = _numbers(limit, "upper", where, 1, "0")
        if kind != "continuous" and lower > upper:
            raise UrdfError(f"{where}: <limit> lower={lower:g} is above upper={upper:g}")
    for tag, attrs in _OPTIONAL_NUMBERS.items():
        for part in el.findall(tag):
            for attr in attrs:
                if part.get(attr) is not None:
                    _numbers(part, attr, where, 1, None, MAX_ABS_DYNAMICS)
    mimic = el.find("mimic")
    if mimic is not None:
        if mimic.get("joint") not in joints:
            raise UrdfError(f"{where}: <mimic> joint={mimic.get('joint')!r} is not a joint of the URDF")
        _numbers(mimic, "multiplier", where, 1, "1")
        _numbers(mimic, "offset", where, 1, "0")


def _check_tree(links: set[str], parent_of: dict[str, str]) -> None:
    roots = sorted(links - parent_of.keys())
    if len(roots) != 1:
        raise UrdfError(f"expected one root link (a link that is no joint's child), found {roots or 'none'}")
    for link in sorted(links):  # every link must reach the root: no loops
        seen = {link}
        while link in parent_of:
            link = parent_of[link]
            if link in seen:
                raise UrdfError(f"the joints form a loop through link {link!r}")
            seen.add(link)
