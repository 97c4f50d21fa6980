"""The goal poses of a scenario: a joint configuration, a position with a rotation, or a 4x4.

A target's form is chosen by its keys, so an error names the form the user meant. Rotations are checked
here: a quaternion must be unit and a matrix orthonormal with det +1, to 1e-6.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Discriminator, Field, Tag, field_validator, model_validator

from urvel.scenario.fields import (
    ANGLE_HELP,
    MAX_POSITION_M,
    Angle,
    AngleVec3,
    Joints,
    Mat3,
    Mat4,
    Position,
    Vec3,
    Vec4,
)


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True, allow_inf_nan=False)


def _check_rotation_matrix(m: list[list[float]]) -> list[list[float]]:
    R = np.asarray(m, dtype=float)
    if np.abs(R @ R.T - np.eye(3)).max() > 1e-6 or abs(np.linalg.det(R) - 1.0) > 1e-6:
        raise ValueError("not a rotation matrix (must be orthonormal with det +1, to 1e-6)")
    return m


class AxisAngle(Strict):
    axis: Vec3 = Field(description="[-] the rotation axis in base_link, non-zero (normalised by urvel)")
    angle: Angle = Field(description=f"[rad] about the axis, right-handed; {ANGLE_HELP}")

    @field_validator("axis")
    @classmethod
    def _nonzero(cls, axis: list[float]) -> list[float]:
        if np.linalg.norm(axis) < 1e-9:
            raise ValueError("axis must be non-zero")
        return axis


SequenceStep = Annotated[tuple[Literal["x", "y", "z"], Angle], Field()]

RPY_HELP = (
    "[rad] [roll, pitch, yaw] about the fixed axes x, y, z (ROS): R = Rz(yaw)·Ry(pitch)·Rx(roll); "
    "MATLAB: eul2rotm([yaw pitch roll], 'ZYX'), the reversed order"
)
SEQUENCE_HELP = (
    "[rad] elementary rotations [[axis, angle], ...], post-multiplied left to right, each about the "
    "current (moving) axes: [[z, a], [x, b]] is R = Rz(a)·Rx(b), MATLAB trotz(a)*trotx(b)"
)


class Rotation(Strict):
    """Exactly one rotation form: rpy, quaternion [w, x, y, z], axis_angle, matrix or sequence."""

    rpy: AngleVec3 | None = Field(default=None, description=RPY_HELP)
    quaternion: Vec4 | None = Field(
        default=None, description="[-] [w, x, y, z], scalar first, unit to 1e-6; MATLAB quat2rotm([w x y z])"
    )
    axis_angle: AxisAngle | None = Field(
        default=None, description="{axis, angle [rad]}: MATLAB axang2rotm([axis angle])"
    )
    matrix: Mat3 | None = Field(default=None, description="[-] 3x3 rotation, orthonormal with det +1 to 1e-6")
    sequence: list[SequenceStep] | None = Field(default=None, description=SEQUENCE_HELP)

    @model_validator(mode="after")
    def _one_form(self) -> Rotation:
        given = [
            k
            for k in ("rpy", "quaternion", "axis_angle", "matrix", "sequence")
            if getattr(self, k) is not None
        ]
        if len(given) != 1:
            raise ValueError(
                f"give exactly one of rpy, quaternion, axis_angle, matrix, sequence (got {given or 'none'})"
            )
        if self.quaternion is not None and abs(np.linalg.norm(self.quaternion) - 1.0) > 1e-6:
            raise ValueError(f"quaternion must be unit to 1e-6 (norm {np.linalg.norm(self.quaternion):.9g})")
        if self.matrix is not None:
            _check_rotation_matrix(self.matrix)
        return self


class JointsTarget(Strict):
    joints: Joints = Field(
        description=f"[rad] one angle per joint; the goal is their forward kinematics; {ANGLE_HELP}"
    )
    # the goal is the forward kinematics of this configuration


class PoseTarget(Strict):
    position: Position = Field(description="[m] tool0 origin in base_link; each coordinate within ±10 m")
    rotation: Rotation = Field(
        description="the tool0 orientation in base_link: exactly one of rpy, quaternion, axis_angle, matrix, sequence"
    )


class MatrixTarget(Strict):
    matrix: Mat4 = Field(
        description="[m] 4x4 homogeneous pose of tool0 in base_link, last row 0 0 0 1; translation [m] within ±10 m"
    )

    @field_validator("matrix")
    @classmethod
    def _homogeneous(cls, m: list[list[float]]) -> list[list[float]]:
        if m[3] != [0, 0, 0, 1]:
            raise ValueError("the last row of a 4x4 pose must be 0 0 0 1")
        _check_rotation_matrix([row[:3] for row in m[:3]])
        if max(abs(row[3]) for row in m[:3]) > MAX_POSITION_M:
            raise ValueError("the translation of a 4x4 pose must be within ±10 m")
        return m


_FORM_TAGS = {"joints": "<joints>", "matrix": "<matrix>"}
_CLASS_TAGS = {"JointsTarget": "<joints>", "PoseTarget": "<pose>", "MatrixTarget": "<matrix>"}


def _target_form(data: Any) -> str | None:
    if isinstance(data, dict):
        return next((tag for key, tag in _FORM_TAGS.items() if key in data), "<pose>")
    return _CLASS_TAGS.get(type(data).__name__)


# The form is chosen by its keys, so an error names the form the user meant.
Target = Annotated[
    Annotated[JointsTarget, Tag("<joints>")]
    | Annotated[PoseTarget, Tag("<pose>")]
    | Annotated[MatrixTarget, Tag("<matrix>")],
    Discriminator(
        _target_form,
        custom_error_type="wrong_form",
        custom_error_message="a target is {joints: [...]}, {position: [...], rotation: {...}} or {matrix: [...]}",
    ),
]
