"""The scenario's pydantic models; urvel.scenario loads and validates them.

Every model forbids unknown keys, so a typo such as ``lamda:`` is an error instead of a silent default.
Numbers are strict, finite and bounded (urvel.scenario.fields). Checks that span several fields raise Located,
so the error still names the key the user wrote.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    Field,
    StrictBool,
    Tag,
    field_validator,
    model_validator,
)

from urvel.robots.registry import REGISTRY
from urvel.scenario.badinput import Located
from urvel.scenario.fields import (
    MAX_LAMBDA,
    MAX_STEPS,
    Configuration,
    Gain,
    Joints,
    JointSpeedLimit,
    Lambda,
    LambdaMax,
    Positive,
    SigmaThreshold,
    Time,
    ToleranceM,
    ToleranceRad,
    Weight,
    by_shape,
    check_frame_name,
    check_name,
    weight_matrix,
)
from urvel.scenario.targets import JointsTarget, Strict, Target


class JointLimits(Strict):
    lower: Joints = Field(description="[rad], each within ±100 rad")
    upper: Joints = Field(description="[rad], each within ±100 rad")


class RobotSpec(Strict):
    model: str | None = None  # a registry name; default ur3e unless urdf is given
    urdf: Path | None = None
    base_frame: str = "base_link"
    tool_frame: str = "tool0"
    joint_velocity_limit: JointSpeedLimit | None = Field(
        default=None, description="[rad/s] in (0, 100], one value or one per joint; default: the model's own"
    )
    joint_position_limits: JointLimits | None = None  # [rad]; default: the model's own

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


class Simulation(Strict):
    dt: Positive = Field(default=0.002, description="[s], > 0 and ≤ duration")
    duration: Positive = Field(
        default=30.0, description=f"[s], > 0; duration / dt at most {MAX_STEPS:.0e} steps"
    )
    initial: Configuration = Field(
        default_factory=lambda: [0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0],
        description="[rad], each within ±100 rad, or the name of a singular entry or joints target",
    )

    @model_validator(mode="after")
    def _steps(self) -> Simulation:
        if self.dt > self.duration:
            raise Located(("simulation", "dt"), f"{self.dt} s is longer than the duration {self.duration} s")
        steps = self.duration / self.dt
        if steps > MAX_STEPS:
            raise Located(
                ("simulation",),
                f"duration {self.duration:g} s at dt {self.dt:g} s is {steps:.3g} steps, more than the limit "
                f"of {MAX_STEPS:.0e} (shorten the duration or raise dt)",
            )
        return self


class Adaptive(Strict):
    lambda_max: LambdaMax = Field(default=0.1, description="λ at σ_min = 0, in (0, 10]")
    sigma_threshold: SigmaThreshold = Field(default=0.05, description="σ below which λ rises, in (0, 10]")


class AdaptiveDamping(Strict):
    adaptive: Adaptive


_WEIGHT_HELP = "diagonal (every entry ≥ 0) or a symmetric positive semi-definite 3x3; entries within ±1000 [1/s]; not both gains zero"


class Weights(Strict):
    position: Weight = Field(
        default_factory=lambda: [1.0, 1.0, 1.0], description=f"K_position: {_WEIGHT_HELP}"
    )
    orientation: Weight = Field(
        default_factory=lambda: [0.5, 0.5, 0.5], description=f"K_orientation: {_WEIGHT_HELP}"
    )

    @model_validator(mode="after")
    def _not_both_zero(self) -> Weights:
        if not (np.any(self.K_position) or np.any(self.K_orientation)):
            raise ValueError(
                "K_position and K_orientation are both zero: the controller would command nothing"
            )
        return self

    @property
    def K_position(self) -> np.ndarray:
        return weight_matrix(self.position)

    @property
    def K_orientation(self) -> np.ndarray:
        return weight_matrix(self.orientation)


Damping = Annotated[
    Annotated[Literal["constant"], Tag("<constant>")] | Annotated[AdaptiveDamping, Tag("<adaptive>")],
    by_shape(
        str="<constant>",
        dict="<adaptive>",
        message="expected constant or {adaptive: {lambda_max, sigma_threshold}}",
    ),
]


class Controller(Strict):
    lambda_: Lambda = Field(
        default=0.05, alias="lambda", description=f"damping λ in [0, {MAX_LAMBDA:g}]; 0 is undamped"
    )
    damping: Damping = "constant"
    weights: Weights = Field(default_factory=Weights)
    velocity_limit: Literal["clip", "scale"] = "clip"
    reset_gain: Gain = Field(
        default=1.0, description="[1/s] in (0, 1000]: u = g·(q_reset − q) while reset is on"
    )
    reset_configuration: Joints | None = Field(
        default=None, description="[rad], each within ±100 rad; default q = 0"
    )


class Event(Strict):
    at: Time = Field(description="[s], in [0, duration)")
    target: str | None = None
    lambda_: Lambda | None = Field(default=None, alias="lambda")
    weights: Weights | None = None
    reset: StrictBool | None = None

    @model_validator(mode="after")
    def _does_something(self) -> Event:
        if self.target is None and self.lambda_ is None and self.weights is None and self.reset is None:
            raise ValueError("an event needs at least one of target, lambda, weights, reset")
        return self


class Tolerance(Strict):
    position: ToleranceM = Field(default=1.0e-3, description="[m] in (0, 10]")
    orientation: ToleranceRad = Field(default=1.0e-2, description="[rad] in (0, π]")


class Scenario(Strict):
    name: str = Field(
        default="scenario", description="names the output folder: letters, digits, _ - ., at most 100"
    )
    robot: RobotSpec = Field(default_factory=RobotSpec)
    simulation: Simulation = Field(default_factory=Simulation)
    controller: Controller = Field(default_factory=Controller)
    targets: dict[str, Target] = Field(default_factory=dict)
    singular: dict[str, Joints] = Field(default_factory=dict, description="[rad], each within ±100 rad")
    schedule: list[Event] = Field(default_factory=list)
    tolerance: Tolerance = Field(default_factory=Tolerance)
    sweep: dict[str, Any] = Field(  # checked by `urvel sweep` (urvel.sweeps): lists, uniform, samples, seed
        default_factory=dict, description="axes for `urvel sweep`: path: [values] or uniform; samples, seed"
    )
    urvel_version: str | None = None  # written into resolved scenarios; ignored on load

    @field_validator("name")
    @classmethod
    def _name(cls, name: str) -> str:
        return check_name(name)

    @model_validator(mode="after")
    def _references(self) -> Scenario:
        for section, table in (("targets", self.targets), ("singular", self.singular)):
            for key in table:
                problem = check_frame_name(key)
                if problem:
                    raise Located((section, key[:100]), problem)
        both = set(self.targets) & set(self.singular)
        if both:
            raise Located(("singular", sorted(both)[0]), "names must be unique across targets and singular")
        if not self.targets and not self.singular:
            raise Located(("targets",), "give at least one target (or a singular configuration to aim at)")
        names = self.goal_names
        for i, event in enumerate(self.schedule):
            if event.target is not None and event.target not in names:
                raise Located(
                    ("schedule", i, "target"),
                    f"unknown target {event.target[:100]!r} (known: {', '.join(names)})",
                )
            if event.at >= self.simulation.duration or round(event.at / self.simulation.dt) >= self.n_steps:
                raise Located(
                    ("schedule", i, "at"), f"{event.at} s is beyond the duration {self.simulation.duration} s"
                )
        initial = self.simulation.initial
        if isinstance(initial, str):
            ok = initial in self.singular or isinstance(self.targets.get(initial), JointsTarget)
            if not ok:
                known = [*self.singular, *(k for k, t in self.targets.items() if isinstance(t, JointsTarget))]
                raise Located(
                    ("simulation", "initial"),
                    f"unknown configuration {initial[:100]!r} (known: {', '.join(known) or 'none'}; or give joint angles)",
                )
        return self

    @property
    def goal_names(self) -> list[str]:
        """Everything a schedule can aim at: the targets, then the singular configurations."""
        return [*self.targets, *self.singular]

    @property
    def n_steps(self) -> int:
        return round(self.simulation.duration / self.simulation.dt)
