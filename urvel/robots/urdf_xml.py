"""The one reader of URDF XML in urvel: safe parsing, the link names and the visuals.

Everything kinematic (joints, origins, axes) is read by Pinocchio and taken from its model
(``urvel/robots/chain.py``); what only the XML holds is read here: the names of the links (a base frame must be
one) and each link's ``<visual>`` shapes (the Rerun recorder checks that something can be drawn).
``urdf_check`` validates the text before anything else reads it.

A document type declaration (and so any entity) is refused before parsing: a URDF needs neither, and
entities can expand without bound.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

MOVING_TYPES = ("revolute", "continuous", "prismatic")  # the joint types urvel simulates, besides fixed
SHAPES = ("cylinder", "box", "sphere", "mesh")  # the visual geometries urvel knows


@dataclass(frozen=True)
class Visual:
    """One ``<visual>`` of a link: its shape, and for a mesh its file name as written
    (``package://…``, ``file://…`` or relative to the URDF)."""

    link: str
    kind: str  # cylinder | box | sphere | mesh
    mesh: str | None = None


@dataclass(frozen=True)
class UrdfDocument:
    """What urvel reads from a URDF's XML itself (the kinematics come from Pinocchio's model)."""

    robot_name: str
    root: str  # the link that is no joint's child
    links: tuple[str, ...]  # in file order
    visuals: tuple[Visual, ...]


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


def parse_urdf(text: str) -> UrdfDocument:
    """The robot's name, root link, links and visuals. Raises ValueError on a DTD, bad XML or no single root."""
    robot = safe_xml(text)
    if robot.tag != "robot":
        raise ValueError(f"not a URDF: the root element is <{robot.tag}>, not <robot>")
    links = tuple(link.get("name", "") for link in robot.findall("link"))
    # direct children only: <transmission> also holds <joint> tags
    children = set()
    for joint in robot.findall("joint"):
        child = joint.find("child")
        if child is None:
            raise ValueError(f"URDF: joint {joint.get('name', '')!r} needs a <child>")
        children.add(child.get("link", ""))
    roots = [name for name in links if name not in children]
    if len(roots) != 1:
        raise ValueError(f"URDF: expected one root link, found {roots}")
    visuals = tuple(v for link in robot.findall("link") for v in _visuals(link))
    return UrdfDocument(robot.get("name", ""), roots[0], links, visuals)


def _visuals(link: ET.Element) -> list[Visual]:
    out = []
    for vis in link.findall("visual"):
        geometry = vis.find("geometry")
        if geometry is None or len(geometry) == 0 or geometry[0].tag not in SHAPES:
            continue
        shape = geometry[0]
        out.append(
            Visual(link.get("name", ""), shape.tag, shape.get("filename") if shape.tag == "mesh" else None)
        )
    return out
