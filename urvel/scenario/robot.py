"""The ``robot:`` section: a built-in model or a URDF, its frames, and the limits that override its own."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import Field, field_validator, model_validator

from urvel.robots.registry import REGISTRY
from urvel.scenario.badinput import Located
from urvel.scenario.fields import ANGLE_HELP, Joints, JointSpeedLimit
from urvel.scenario.targets import Strict


class JointLimits(Strict):
    lower: Joints = Field(description=f"[rad] the lowest angle of each joint; {ANGLE_HELP}")
    upper: Joints = Field(description=f"[rad] the highest angle of each joint; {ANGLE_HELP}")


class RobotSpec(Strict):
    model: str | None = Field(
        default=None,
        description=f"a built-in model: {', '.join(REGISTRY)} (urvel robots lists them); default ur3e unless urdf is given",
    )
    urdf: Path | None = Field(
        default=None, description="the URDF file of any other arm, relative to the scenario file"
    )
    base_frame: str = Field(
        default="base_link", description="the frame goal poses are given in: a link fixed to the root"
    )
    tool_frame: str = Field(default="tool0", description="the frame the controller drives to the goals")
    joint_velocity_limit: JointSpeedLimit | None = Field(
        default=None, description="[rad/s] in (0, 100], one value or one per joint; default: the model's own"
    )
    joint_position_limits: JointLimits | None = Field(
        default=None, description="[rad] {lower: [...], upper: [...]}; default: the model's own"
    )

    @field_validator("urdf")
    @classmethod
    def _openable(cls, path: Path | None) -> Path | None:
        # a name the system cannot even look up (ENAMETOOLONG, a NUL) would fail later as an OSError
        if path is not None and "\0" in str(path):
            raise ValueError("a path cannot hold a NUL character")
        if path is not None and (len(str(path)) > 4096 or any(len(p.encode()) > 255 for p in path.parts)):
            raise ValueError("path too long (at most 255 bytes a component, 4096 in all)")
        return path

    @model_validator(mode="before")
    @classmethod
    def _default_model(cls, data: Any) -> Any:
        if isinstance(data, dict) and data.get("model") is None and data.get("urdf") is None:
            return {**data, "model": "ur3e"}
        return data

    @model_validator(mode="after")
    def _source(self) -> RobotSpec:
        if self.model is not None and self.urdf is not None:
            raise ValueError("give either model or urdf, not both")
        if self.model is not None and self.model not in REGISTRY:
            raise Located(
                ("robot", "model"), f"unknown robot {self.model[:100]!r} (known: {', '.join(REGISTRY)})"
            )
        return self

    @property
    def model_name(self) -> str:
        return self.model if self.model is not None else Path(str(self.urdf)).stem
