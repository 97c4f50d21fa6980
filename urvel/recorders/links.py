"""A URDF's kinematic tree, and the parent_from_child transform of every joint for a whole chunk of q.

``/tf`` (MCAP) and the animated robot (Rerun) both need, per step, each moving joint's child link in its
parent link: ``parent_from_child(q) = origin · Rot(axis, q)`` for a revolute joint and
``origin · Trans(axis · q)`` for a prismatic one. The fixed joints are constant (``/tf_static``).

The tree is parsed from the URDF text with ``xml.etree`` (no ROS, no Pinocchio), so it also checks the
generated DH URDFs independently. A document type declaration (and so any entity) is refused before
parsing: a URDF needs neither, and entities can expand without bound. ``joint_transforms`` works on all n steps at once in numpy, in closed
form: no per-step Python.

Quaternions here are ``[x, y, z, w]`` (ROS and Rerun order), unit, and rotate child vectors into the
parent frame.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from urvel.recorders.quaternions import (  # re-exported: the recorders and tests import them from here
    matrix_from_quat_xyzw,
    matrix_from_xyz_quat,
    quat_multiply,
    quat_rotate,
    quat_xyzw_from_matrix,
    quat_xyzw_from_rpy,
)

__all__ = [
    "LinkTree",
    "UrdfJoint",
    "Visual",
    "matrix_from_quat_xyzw",
    "matrix_from_xyz_quat",
    "parse_urdf",
    "quat_xyzw_from_matrix",
    "quat_xyzw_from_rpy",
    "safe_xml",
]

MOVING_TYPES = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class UrdfJoint:
    """One URDF joint: its child link sits at ``origin`` in the parent link when the joint is at 0."""

    name: str
    type: str  # revolute | continuous | prismatic | fixed
    parent: str  # parent link name
    child: str  # child link name
    xyz: np.ndarray  # (3,) origin translation [m]
    quat_xyzw: np.ndarray  # (4,) origin rotation
    axis: np.ndarray  # (3,) unit axis in the joint frame (URDF default x); unused when fixed
    mimic: tuple[str, float, float] | None = None  # (joint, multiplier, offset): q = m·q_joint + offset

    @property
    def parent_from_child_at_zero(self) -> np.ndarray:
        """The origin as a 4x4 homogeneous matrix."""
        return matrix_from_xyz_quat(self.xyz, self.quat_xyzw)


@dataclass(frozen=True)
class Visual:
    """One ``<visual>`` of a link: a primitive or a mesh at ``xyz``/``quat_xyzw`` in the link frame.

    ``size`` is (radius, length) for a cylinder (its axis is the local z), (x, y, z) for a box, (radius,)
    for a sphere and the (x, y, z) scale for a mesh [m].
    """

    link: str
    kind: str  # cylinder | box | sphere | mesh
    size: tuple[float, ...]
    xyz: np.ndarray  # (3,)
    quat_xyzw: np.ndarray  # (4,)
    mesh: str | None = None  # filename as written (package://…, file://… or relative)
    rgba: tuple[float, float, float, float] | None = None


@dataclass(frozen=True)
class LinkTree:
    """A URDF's links and joints, split into moving joints (for /tf) and fixed ones (for /tf_static)."""

    robot_name: str
    root: str  # the link that is no joint's child
    moving: tuple[UrdfJoint, ...]  # in file order
    fixed: tuple[UrdfJoint, ...]  # in file order
    links: tuple[str, ...]
    visuals: tuple[Visual, ...] = field(default=())

    @property
    def moving_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.moving)

    def joint_transforms(
        self, q: np.ndarray, joint_names: Sequence[str] | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """parent_from_child of every moving joint, for every row of q.

        q: (n, nv) joint positions [rad or m], columns named by ``joint_names`` (default: ``moving_names``).
        A moving joint missing from ``joint_names`` follows its ``<mimic>``, or stays at 0.
        Returns translations (n, J, 3) [m] and quaternions xyzw (n, J, 4), J = len(self.moving).
        """
        q = np.atleast_2d(np.asarray(q, dtype=float))
        values = self._joint_values(q, list(self.moving_names if joint_names is None else joint_names))
        n, J = q.shape[0], len(self.moving)
        xyz0 = np.array([j.xyz for j in self.moving]).reshape(J, 3)
        quat0 = np.array([j.quat_xyzw for j in self.moving]).reshape(J, 4)
        axis = np.array([j.axis for j in self.moving]).reshape(J, 3)
        prismatic = np.array([j.type == "prismatic" for j in self.moving], dtype=bool)

        half = 0.5 * np.where(prismatic, 0.0, values)  # (n, J)
        rot = np.empty((n, J, 4))
        rot[..., :3] = axis * np.sin(half)[..., None]
        rot[..., 3] = np.cos(half)
        quat = quat_multiply(quat0, rot)

        xyz = np.broadcast_to(xyz0, (n, J, 3)).copy()
        if prismatic.any():
            shift = axis * np.where(prismatic, values, 0.0)[..., None]  # (n, J, 3), in the joint frame
            xyz += quat_rotate(np.broadcast_to(quat0, (n, J, 4)), shift)
        return xyz, quat

    def _joint_values(self, q: np.ndarray, names: list[str]) -> np.ndarray:
        if q.shape[1] != len(names):
            raise ValueError(f"q has {q.shape[1]} columns but {len(names)} joint names were given")
        column = {name: i for i, name in enumerate(names)}
        out = np.zeros((q.shape[0], len(self.moving)))
        for i, j in enumerate(self.moving):
            if j.name in column:
                out[:, i] = q[:, column[j.name]]
            elif j.mimic is not None and j.mimic[0] in column:
                out[:, i] = j.mimic[1] * q[:, column[j.mimic[0]]] + j.mimic[2]
        return out


def safe_xml(text: str, comments: bool = False) -> ET.Element:
    """The root element of XML text that has no DTD; raises ValueError (the line and column) otherwise.

    comments: keep ``<!-- -->`` comments in the tree (to write the document back).
    """
    for marker in ("<!DOCTYPE", "<!ENTITY"):
        if marker in text:
            line = text.count("\n", 0, text.index(marker)) + 1
            raise ValueError(f"line {line}: {marker} is not allowed (a URDF needs no DTD or entities)")
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=comments))
    try:
        return ET.fromstring(text, parser=parser)
    except ET.ParseError as exc:
        raise ValueError(f"not well-formed XML: {exc}") from None


def parse_urdf(text: str) -> LinkTree:
    """Parse URDF text into a LinkTree. Raises ValueError on a DTD, bad XML or a malformed tree."""
    robot = safe_xml(text)
    if robot.tag != "robot":
        raise ValueError(f"not a URDF: the root element is <{robot.tag}>, not <robot>")
    materials = {m.get("name"): _rgba(m) for m in robot.findall("material")}
    links = tuple(link.get("name", "") for link in robot.findall("link"))
    visuals = tuple(v for link in robot.findall("link") for v in _visuals(link, materials))

    moving, fixed, children = [], [], set()
    for el in robot.findall("joint"):  # direct children only: <transmission> also holds <joint> tags
        joint = _joint(el)
        if joint.child in children:
            raise ValueError(f"URDF: link {joint.child!r} is the child of two joints")
        children.add(joint.child)
        (fixed if joint.type == "fixed" else moving).append(joint)
    roots = [name for name in links if name not in children]
    if len(roots) != 1:
        raise ValueError(f"URDF: expected one root link, found {roots}")
    return LinkTree(robot.get("name", ""), roots[0], tuple(moving), tuple(fixed), links, visuals)


def _floats(text: str | None, default: Sequence[float]) -> np.ndarray:
    return np.array([float(v) for v in text.split()]) if text else np.array(default, dtype=float)


def _origin(el: ET.Element) -> tuple[np.ndarray, np.ndarray]:
    origin = el.find("origin")
    if origin is None:
        return np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0])
    xyz = _floats(origin.get("xyz"), (0, 0, 0))
    return xyz, quat_xyzw_from_rpy(*_floats(origin.get("rpy"), (0, 0, 0)))


def _joint(el: ET.Element) -> UrdfJoint:
    name, kind = el.get("name", ""), el.get("type", "")
    if kind not in MOVING_TYPES and kind != "fixed":
        raise ValueError(
            f"URDF: joint {name!r}: type {kind!r} is not supported (only {MOVING_TYPES} and fixed)"
        )
    parent, child = el.find("parent"), el.find("child")
    if parent is None or child is None:
        raise ValueError(f"URDF: joint {name!r} needs a <parent> and a <child>")
    xyz, quat = _origin(el)
    axis_el = el.find("axis")
    axis = _floats(axis_el.get("xyz") if axis_el is not None else None, (1, 0, 0))
    norm = np.linalg.norm(axis)
    if kind != "fixed" and norm == 0:
        raise ValueError(f"URDF: joint {name!r}: zero axis")
    mimic_el = el.find("mimic")
    mimic = None
    if mimic_el is not None:
        mimic = (
            mimic_el.get("joint", ""),
            float(mimic_el.get("multiplier", 1.0)),
            float(mimic_el.get("offset", 0.0)),
        )
    return UrdfJoint(
        name, kind, parent.get("link", ""), child.get("link", ""), xyz, quat, axis / (norm or 1.0), mimic
    )


def _rgba(material: ET.Element | None) -> tuple[float, float, float, float] | None:
    color = material.find("color") if material is not None else None
    if color is None or not color.get("rgba"):
        return None
    r, g, b, a = _floats(color.get("rgba"), ())
    return float(r), float(g), float(b), float(a)


def _visuals(link: ET.Element, materials: dict) -> list[Visual]:
    out = []
    for vis in link.findall("visual"):
        geometry = vis.find("geometry")
        if geometry is None or len(geometry) == 0:
            continue
        shape = geometry[0]
        mesh = None
        if shape.tag == "cylinder":
            size = (float(shape.get("radius", 0)), float(shape.get("length", 0)))
        elif shape.tag == "box":
            size = tuple(float(v) for v in _floats(shape.get("size"), (0, 0, 0)))
        elif shape.tag == "sphere":
            size = (float(shape.get("radius", 0)),)
        elif shape.tag == "mesh":
            size = tuple(float(v) for v in _floats(shape.get("scale"), (1, 1, 1)))
            mesh = shape.get("filename")
        else:
            continue
        material = vis.find("material")
        rgba = _rgba(material)
        if rgba is None and material is not None:
            rgba = materials.get(material.get("name"))
        xyz, quat = _origin(vis)
        out.append(Visual(link.get("name", ""), shape.tag, size, xyz, quat, mesh, rgba))
    return out
