"""The scenario format (SPEC §4): pydantic models, YAML loading, ``--set`` overrides and dumping.

Validation happens once, here, at the boundary. Every model forbids unknown keys, so a typo such as
``lamda:`` is an error instead of a silent default. Angles accept numbers [rad] or safe expressions.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationError,
    field_validator,
    model_validator,
)

from urvel import __version__
from urvel.angles import AngleError, parse_number
from urvel.robots import REGISTRY


class ScenarioError(ValueError):
    """Bad input: a file, a key path inside it, and what is wrong. Printed as one line, exit code 2."""

    def __init__(self, file: str, key: str, what: str):
        super().__init__(f"{file}: {key}: {what}" if key else f"{file}: {what}")
        self.file, self.key, self.what = file, key, what


def _angle(value: object) -> float:
    try:
        return parse_number(value)
    except AngleError as exc:
        raise ValueError(str(exc)) from None


Angle = Annotated[float, BeforeValidator(_angle)]
Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
Mat3 = Annotated[list[Vec3], Field(min_length=3, max_length=3)]
Vec4 = Annotated[list[float], Field(min_length=4, max_length=4)]
Mat4 = Annotated[list[Vec4], Field(min_length=4, max_length=4)]
Joints = Annotated[list[Angle], Field(min_length=1)]
AngleVec3 = Annotated[list[Angle], Field(min_length=3, max_length=3)]
NonNegative = Annotated[float, Field(ge=0.0)]
Positive = Annotated[float, Field(gt=0.0)]
NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)


def _check_rotation_matrix(m: list[list[float]]) -> list[list[float]]:
    R = np.asarray(m, dtype=float)
    if np.abs(R @ R.T - np.eye(3)).max() > 1e-6 or abs(np.linalg.det(R) - 1.0) > 1e-6:
        raise ValueError("not a rotation matrix (must be orthonormal with det +1, to 1e-6)")
    return m


class AxisAngle(Strict):
    axis: Vec3
    angle: Angle

    @field_validator("axis")
    @classmethod
    def _nonzero(cls, axis: list[float]) -> list[float]:
        if np.linalg.norm(axis) < 1e-9:
            raise ValueError("axis must be non-zero")
        return axis


SequenceStep = Annotated[tuple[Literal["x", "y", "z"], Angle], Field()]


class Rotation(Strict):
    """Exactly one of the rotation forms of SPEC §4."""

    rpy: AngleVec3 | None = None
    quaternion: Vec4 | None = None  # [w, x, y, z]
    axis_angle: AxisAngle | None = None
    matrix: Mat3 | None = None
    sequence: list[SequenceStep] | None = None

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
    joints: Joints  # [rad]: the goal is the forward kinematics of this configuration


class PoseTarget(Strict):
    position: Vec3  # [m], tool0 origin in base_link
    rotation: Rotation


class MatrixTarget(Strict):
    matrix: Mat4

    @field_validator("matrix")
    @classmethod
    def _homogeneous(cls, m: list[list[float]]) -> list[list[float]]:
        if m[3] != [0, 0, 0, 1]:
            raise ValueError("the last row of a 4x4 pose must be 0 0 0 1")
        _check_rotation_matrix([row[:3] for row in m[:3]])
        return m


def _target_form(data: Any) -> str:
    if isinstance(data, dict):
        return "Joints" if "joints" in data else "Matrix" if "matrix" in data else "Pose"
    return type(data).__name__.removesuffix("Target")


# The form is chosen by its keys, so an error names the form the user meant.
Target = Annotated[
    Annotated[JointsTarget, Tag("Joints")]
    | Annotated[PoseTarget, Tag("Pose")]
    | Annotated[MatrixTarget, Tag("Matrix")],
    Discriminator(_target_form),
]


class JointLimits(Strict):
    lower: Joints
    upper: Joints


class RobotSpec(Strict):
    model: str | None = None  # a registry name; default ur3e unless urdf is given
    urdf: Path | None = None
    base_frame: str = "base_link"
    tool_frame: str = "tool0"
    joint_velocity_limit: Positive | list[Positive] | None = None  # [rad/s]; default: the model's own
    joint_position_limits: JointLimits | None = None  # [rad]; default: the model's own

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
            raise _Located(("robot", "model"), f"unknown robot {self.model!r} (known: {', '.join(REGISTRY)})")
        return self

    @property
    def model_name(self) -> str:
        return self.model if self.model is not None else Path(str(self.urdf)).stem


class Simulation(Strict):
    dt: Positive = 0.002  # [s]
    duration: Positive = 30.0  # [s]
    initial: Joints | str = Field(
        default_factory=lambda: [0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0]
    )


class Adaptive(Strict):
    lambda_max: Positive = 0.1
    sigma_threshold: Positive = 0.05


class AdaptiveDamping(Strict):
    adaptive: Adaptive


Weight = Vec3 | Mat3


def _weight_matrix(w: Weight) -> np.ndarray:
    a = np.asarray(w, dtype=float)
    return np.diag(a) if a.ndim == 1 else a


class Weights(Strict):
    position: Weight = Field(default_factory=lambda: [1.0, 1.0, 1.0])  # diagonal of K_position, or 3x3
    orientation: Weight = Field(default_factory=lambda: [0.5, 0.5, 0.5])  # diagonal of K_orientation, or 3x3

    @property
    def K_position(self) -> np.ndarray:
        return _weight_matrix(self.position)

    @property
    def K_orientation(self) -> np.ndarray:
        return _weight_matrix(self.orientation)


class Controller(Strict):
    lambda_: NonNegative = Field(0.05, alias="lambda")
    damping: Annotated[Literal["constant"] | AdaptiveDamping, Field(union_mode="left_to_right")] = "constant"
    weights: Weights = Field(default_factory=Weights)
    velocity_limit: Literal["clip", "scale"] = "clip"
    reset_gain: Positive = 1.0  # [1/s]: u = g·(q_reset − q) while reset is on
    reset_configuration: Joints | None = None  # [rad]; default q = 0


class Event(Strict):
    at: NonNegative  # [s]
    target: str | None = None
    lambda_: NonNegative | None = Field(None, alias="lambda")
    weights: Weights | None = None
    reset: bool | None = None

    @model_validator(mode="after")
    def _does_something(self) -> Event:
        if self.target is None and self.lambda_ is None and self.weights is None and self.reset is None:
            raise ValueError("an event needs at least one of target, lambda, weights, reset")
        return self


class Tolerance(Strict):
    position: Positive = 1.0e-3  # [m]
    orientation: Positive = 1.0e-2  # [rad]


class Scenario(Strict):
    name: str = "scenario"
    robot: RobotSpec = Field(default_factory=RobotSpec)
    simulation: Simulation = Field(default_factory=Simulation)
    controller: Controller = Field(default_factory=Controller)
    targets: dict[str, Target] = Field(default_factory=dict)
    singular: dict[str, Joints] = Field(default_factory=dict)
    schedule: list[Event] = Field(default_factory=list)
    tolerance: Tolerance = Field(default_factory=Tolerance)
    sweep: dict[str, Annotated[list[Any], Field(min_length=1)]] = Field(default_factory=dict)
    urvel_version: str | None = None  # written into resolved scenarios; ignored on load

    @field_validator("name")
    @classmethod
    def _name(cls, name: str) -> str:
        if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
            raise ValueError("name may hold only letters, digits, '_', '-' and '.' (it names a folder)")
        return name

    @model_validator(mode="after")
    def _references(self) -> Scenario:
        for key in (*self.targets, *self.singular):
            if not NAME.match(key):
                raise ValueError(f"frame name {key!r} must be an identifier (letters, digits, '_')")
        both = set(self.targets) & set(self.singular)
        if both:
            raise ValueError(f"names must be unique across targets and singular: {sorted(both)}")
        if not self.targets and not self.singular:
            raise ValueError("give at least one target (or a singular configuration to aim at)")
        names = self.goal_names
        for i, event in enumerate(self.schedule):
            if event.target is not None and event.target not in names:
                raise _Located(
                    ("schedule", i, "target"), f"unknown target {event.target!r} (known: {', '.join(names)})"
                )
            if round(event.at / self.simulation.dt) >= self.n_steps:
                raise _Located(
                    ("schedule", i, "at"), f"{event.at} s is beyond the duration {self.simulation.duration} s"
                )
        initial = self.simulation.initial
        if isinstance(initial, str):
            ok = initial in self.singular or isinstance(self.targets.get(initial), JointsTarget)
            if not ok:
                known = [*self.singular, *(k for k, t in self.targets.items() if isinstance(t, JointsTarget))]
                raise _Located(
                    ("simulation", "initial"),
                    f"unknown configuration {initial!r} (known: {', '.join(known) or 'none'}; or give joint angles)",
                )
        return self

    @property
    def goal_names(self) -> list[str]:
        """Everything a schedule can aim at: the targets, then the singular configurations."""
        return [*self.targets, *self.singular]

    @property
    def n_steps(self) -> int:
        return round(self.simulation.duration / self.simulation.dt)


class _Located(ValueError):
    """A model-level error that knows its key path (pydantic would report it at the model's root)."""

    def __init__(self, loc: tuple[str | int, ...], what: str):
        super().__init__(what)
        self.loc, self.what = loc, what


# YAML 1.1 wants a dot in floats, so PyYAML reads 1e-3 as a string. This resolver reads it as a float.
class _Loader(yaml.SafeLoader):
    pass


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+][0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


_UNION_MEMBER = re.compile(
    r"^(.*\[.*|str|float|int|bool|constrained-\w+|function-\w+|Joints|Pose|Matrix|AdaptiveDamping)$"
)


def _key_path(loc: tuple[str | int, ...]) -> str:
    # pydantic puts union member names ("JointsTarget", "list[...]") and aliases in loc; keep real keys.
    parts = [str(p) for p in loc if not (isinstance(p, str) and _UNION_MEMBER.match(p))]
    return ".".join(parts) or "<root>"


def _first_error(exc: ValidationError) -> tuple[str, str]:
    errors = exc.errors()
    # A union reports one error per member; the member whose keys match gives the useful message.
    err = min(errors, key=lambda e: len(_key_path(tuple(e["loc"]))))
    ctx_error = (err.get("ctx") or {}).get("error")
    if isinstance(ctx_error, _Located):
        return ".".join(str(p) for p in ctx_error.loc), ctx_error.what
    msg = err["msg"]
    for prefix in ("Value error, ", "Assertion failed, "):
        msg = msg.removeprefix(prefix)
    if err["type"] == "extra_forbidden":
        msg = "unknown key"
    return _key_path(tuple(err["loc"])), msg


def validate(data: object, file: str) -> Scenario:
    """Validate a scenario mapping; raise ScenarioError naming the file and key path."""
    if not isinstance(data, dict):
        raise ScenarioError(file, "", "a scenario must be a YAML mapping")
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        key, what = _first_error(exc)
        raise ScenarioError(file, key, what) from None


def read_yaml(path: Path) -> Any:
    """Parse a YAML file; a missing file or a syntax error becomes a ScenarioError."""
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ScenarioError(str(path), "", "file not found") from None
    except OSError as exc:
        raise ScenarioError(str(path), "", exc.strerror or str(exc)) from None
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "yaml"
        raise ScenarioError(str(path), where, f"YAML syntax error: {exc.problem or exc.context}") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(str(path), "", f"YAML error: {exc}") from None


def parse_value(text: str) -> Any:
    """A ``--set`` value, read as YAML so that numbers, lists and names all work."""
    return yaml.load(text, Loader=_Loader)


def set_path(data: dict, path: str, value: Any) -> None:
    """Set ``a.b.0.c`` inside nested dicts and lists, creating mappings on the way."""
    parts = path.split(".")
    node: Any = data
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise KeyError(".".join(parts[: i + 1]))
            if last:
                node[int(part)] = value
            else:
                node = node[int(part)]
        elif isinstance(node, dict):
            if last:
                node[part] = value
            else:
                node = node.setdefault(part, {})
        else:
            raise KeyError(".".join(parts[: i + 1]))


def apply_overrides(data: dict, overrides: list[str], file: str) -> dict:
    """Apply ``path=value`` overrides to a raw scenario mapping (it is validated afterwards)."""
    for item in overrides:
        path, sep, text = item.partition("=")
        if not sep or not path:
            raise ScenarioError(file, "--set", f"expected path=value, got {item!r}")
        try:
            set_path(data, path.strip(), parse_value(text))
        except KeyError as exc:
            raise ScenarioError(file, str(exc.args[0]), "no such key to set") from None
        except yaml.YAMLError:
            raise ScenarioError(file, path, f"cannot read value {text!r}") from None
    return data


def load(path: Path, overrides: list[str] = ()) -> tuple[Scenario, dict]:
    """Load and validate a scenario file; return the model and the raw mapping it came from."""
    data = read_yaml(path)
    if isinstance(data, dict):
        data = apply_overrides(data, list(overrides), str(path))
    return validate(data, str(path)), data


def dump(scenario: Scenario) -> str:
    """The resolved scenario as YAML, every default filled in, with the urvel version."""
    data = scenario.model_dump(mode="json", by_alias=True, exclude_none=True)
    data["urvel_version"] = __version__
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=120)
