"""Files and readers shared by the robot-input tests: UR's UR3e URDF, scenarios, the recorded description."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from rosbags.highlevel import AnyReader

UR3E_URDF = Path(__file__).parent / "data" / "ur3e_ur_description.urdf"
START = "[0, -pi/2, pi/2, -pi/2, -pi/2, 0]"
TARGET = "{t1: {joints: [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]}}"


def write_scenario(folder: Path, robot: str, extra: str = "", duration: float = 0.2) -> None:
    """s.yaml in folder: the robot (a YAML flow mapping), one joints target, and any extra sections."""
    (folder / "s.yaml").write_text(
        f"name: t\nrobot: {robot}\nsimulation: {{duration: {duration}, initial: {START}}}\n"
        f"targets: {TARGET}\n{extra}"
    )


def ur3e_text() -> str:
    return UR3E_URDF.read_text()


def robot_description(mcap: Path) -> str:
    """The /robot_description string of an MCAP, decoded with rosbags."""
    with AnyReader([mcap]) as reader:
        (conn,) = [c for c in reader.connections if c.topic == "/robot_description"]
        ((_, _, raw),) = list(reader.messages(connections=[conn]))
        return reader.deserialize(raw, conn.msgtype).data


def urdf_joints(urdf_text: str) -> dict[str, ET.Element]:
    return {el.get("name"): el for el in ET.fromstring(urdf_text).findall("joint")}
