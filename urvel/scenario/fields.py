"""The scenario's value types: strict finite numbers with physical bounds, angles, weights and names.

Every number is a real number of its own type: ``true`` is not 1, ``"0.5"`` is not 0.5, and NaN or inf
is never one (urvel.scenario.badinput refuses them anywhere in a file before these types see it). Each quantity
has an upper bound far beyond any UR arm, so a typo such as ``1e300`` is refused instead of turning into
inf inside the loop. Unions choose their member by the value's shape, so an error names the form the
user meant.
"""

from __future__ import annotations

import math
import re
from typing import Annotated, Any

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    Discriminator,
    Field,
    Strict,
    Tag,
    WithJsonSchema,
)

from urvel.scenario.angles import MAX_CHARS, AngleError, parse_number

MAX_ANGLE_RAD = 100.0  # about 16 turns; UR joints span ±2π
MAX_POSITION_M = 10.0  # the longest reach of a UR (the UR20) is 1.75 m
MAX_LAMBDA = 10.0  # damping λ and λ_max; useful values are 0.01 to 0.2
MAX_SIGMA = 10.0  # the σ threshold of adaptive damping; σ of a UR Jacobian is at most about 2
MAX_WEIGHT_PER_S = 1000.0  # every entry of K_position, K_orientation [1/s]
MAX_GAIN_PER_S = 1000.0  # reset gain
MAX_JOINT_SPEED_RAD_S = 100.0  # UR joints manage about π rad/s
MAX_TOLERANCE_M = 10.0
MAX_TOLERANCE_RAD = math.pi  # an orientation error is at most π
MAX_MAGNITUDE = 1.0e6  # any other number: quaternion, axis and matrix entries
MAX_STEPS = 100_000_000  # duration / dt: 8 to 40 minutes of stepping (5 to 20 µs a step)
MAX_NAME_CHARS = 100

SAFE_NAME = re.compile(rf"[A-Za-z0-9][A-Za-z0-9_.-]{{0,{MAX_NAME_CHARS - 1}}}")
FRAME_NAME = re.compile(rf"[A-Za-z_][A-Za-z0-9_]{{0,{MAX_NAME_CHARS - 1}}}")


def bounds(ge: float | None = None, le: float | None = None, gt: float | None = None) -> Any:
    """``Annotated[float, Strict(), bounds(...)]``: a strict finite float (an int is accepted, a bool or a
    string is not) within the bounds. Spelled out, not built by a function, so a type checker sees a float.
    """
    return Field(ge=ge, le=le, gt=gt)


Real = Annotated[float, Strict(), bounds(-MAX_MAGNITUDE, MAX_MAGNITUDE)]
# [s]; dt and duration, bounded by the step count (urvel.scenario.models.Simulation)
Positive = Annotated[float, Strict(), bounds(gt=0.0)]
Lambda = Annotated[float, Strict(), bounds(0.0, MAX_LAMBDA)]
PositionCoordinate = Annotated[float, Strict(), bounds(-MAX_POSITION_M, MAX_POSITION_M)]
LambdaMax = Annotated[float, Strict(), bounds(le=MAX_LAMBDA, gt=0.0)]
SigmaThreshold = Annotated[float, Strict(), bounds(le=MAX_SIGMA, gt=0.0)]
Gain = Annotated[float, Strict(), bounds(le=MAX_GAIN_PER_S, gt=0.0)]  # [1/s]
Time = Annotated[float, Strict(), bounds(ge=0.0)]  # [s]
ToleranceM = Annotated[float, Strict(), bounds(le=MAX_TOLERANCE_M, gt=0.0)]
ToleranceRad = Annotated[float, Strict(), bounds(le=MAX_TOLERANCE_RAD, gt=0.0)]
JointSpeed = Annotated[float, Strict(), bounds(le=MAX_JOINT_SPEED_RAD_S, gt=0.0)]


def _angle(value: object) -> float:
    """The angle [rad] within ±MAX_ANGLE_RAD; beyond, an error that suggests ``deg`` if it fits in degrees."""
    try:
        angle = parse_number(value)
    except AngleError as exc:
        raise ValueError(str(exc)) from None
    if abs(angle) > MAX_ANGLE_RAD:
        hint = f" (for degrees, write {value}deg)" if abs(math.radians(angle)) <= MAX_ANGLE_RAD else ""
        raise ValueError(f"{angle:g} rad is beyond ±{MAX_ANGLE_RAD:g} rad{hint}")
    return angle


# What an editor checks an angle against: a number, or a string of the expression's characters (the
# parser, urvel.scenario.angles, is the judge; this pattern only keeps an editor from underlining it).
ANGLE_PATTERN = r"^\s*(?:[-+*/().0-9eE\s]|pi|tau)+(?:\s*deg)?\s*$"
ANGLE_JSON_SCHEMA = {
    "anyOf": [
        {"type": "number", "minimum": -MAX_ANGLE_RAD, "maximum": MAX_ANGLE_RAD},
        {"type": "string", "maxLength": MAX_CHARS, "pattern": ANGLE_PATTERN},
    ]
}
ANGLE_HELP = (
    f"each a number [rad] within ±{MAX_ANGLE_RAD:g} or an expression: pi/2, -pi/3, 2*pi/3, 90deg "
    "(180 is 180 rad: write 180deg for degrees)"
)
Angle = Annotated[
    float,
    BeforeValidator(_angle),  # bounds included; the schema states them for editors
    WithJsonSchema(ANGLE_JSON_SCHEMA),
]
Vec3 = Annotated[list[Real], Field(min_length=3, max_length=3)]
Vec4 = Annotated[list[Real], Field(min_length=4, max_length=4)]
Mat3 = Annotated[list[Vec3], Field(min_length=3, max_length=3)]
Mat4 = Annotated[list[Vec4], Field(min_length=4, max_length=4)]
Position = Annotated[list[PositionCoordinate], Field(min_length=3, max_length=3)]
Joints = Annotated[list[Angle], Field(min_length=1)]
AngleVec3 = Annotated[list[Angle], Field(min_length=3, max_length=3)]


def by_shape(**tags: str) -> Any:
    """A discriminator that picks a union member by the value's Python type: list, dict, str or number."""
    message = tags.pop("message")

    def pick(value: Any) -> str | None:
        if isinstance(value, BaseModel):  # serializing: a model came from a mapping
            return tags.get("dict")
        if isinstance(value, list) and "nested" in tags and value and isinstance(value[0], list):
            return tags["nested"]
        if isinstance(value, bool):
            return None
        for kind, types in (("list", list), ("dict", dict), ("str", str), ("number", int | float)):
            if kind in tags and isinstance(value, types):
                return tags[kind]
        return None

    return Discriminator(pick, custom_error_type="wrong_form", custom_error_message=message)


# --- weights -------------------------------------------------------------------------------------------

WeightEntry = Annotated[float, Strict(), bounds(-MAX_WEIGHT_PER_S, MAX_WEIGHT_PER_S)]
_Diagonal = Annotated[list[WeightEntry], Field(min_length=3, max_length=3)]
_Square = Annotated[list[_Diagonal], Field(min_length=3, max_length=3)]


def _check_weight(w: list) -> list:
    """A diagonal ≥ 0, or a symmetric positive semi-definite 3x3 matrix.

    One of the two gains may be zero (K_orientation = 0 is position-only control); ``Weights`` refuses
    both at zero, which would command nothing.
    """
    K = np.asarray(w, dtype=float)
    if K.ndim == 1:
        if np.any(K < 0):
            raise ValueError(f"a diagonal weight needs every entry ≥ 0, got {w}")
        return w
    tol = 1e-9 * float(np.abs(K).max())
    if np.abs(K - K.T).max() > tol:
        raise ValueError(f"a weight matrix must be symmetric, got {w}")
    smallest = float(np.linalg.eigvalsh(K).min())
    if smallest < -tol:
        raise ValueError(
            f"a weight matrix must be positive semi-definite (smallest eigenvalue {smallest:.6g})"
        )
    return w


Weight = Annotated[
    Annotated[_Diagonal, Tag("<diagonal>")] | Annotated[_Square, Tag("<3x3>")],
    by_shape(list="<diagonal>", nested="<3x3>", message="expected a diagonal [a, b, c] or a 3x3 matrix"),
    AfterValidator(_check_weight),
]


def weight_matrix(w: list) -> np.ndarray:
    a = np.asarray(w, dtype=float)
    return np.diag(a) if a.ndim == 1 else a


# --- per-joint values and configurations ---------------------------------------------------------------

JointSpeedLimit = Annotated[
    Annotated[JointSpeed, Tag("<one>")] | Annotated[list[JointSpeed], Tag("<each>")],
    by_shape(number="<one>", list="<each>", message="expected a speed [rad/s] or one per joint"),
]
Configuration = Annotated[
    Annotated[Joints, Tag("<joints>")] | Annotated[str, Tag("<name>")],
    by_shape(
        list="<joints>", str="<name>", message="expected joint angles [rad] or the name of a configuration"
    ),
]


def check_name(name: str) -> str:
    if not SAFE_NAME.fullmatch(name):
        raise ValueError(
            f"name must start with a letter or digit, hold only letters, digits, '_', '-' and '.', and be "
            f"at most {MAX_NAME_CHARS} characters (it names a folder)"
        )
    return name


def check_frame_name(name: str) -> str | None:
    """None if ``name`` may name a target frame, else what is wrong."""
    if FRAME_NAME.fullmatch(name):
        return None
    return f"frame name {name[:MAX_NAME_CHARS]!r} must be an identifier (letters, digits, '_'; at most {MAX_NAME_CHARS})"
