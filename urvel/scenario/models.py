"""The scenario's pydantic models; urvel.scenario loads and validates them.

Every model forbids unknown keys, so a typo such as ``lamda:`` is an error instead of a silent default.
Numbers are strict, finite and bounded (urvel.scenario.fields). Checks that span several fields raise Located,
so the error still names the key the user wrote.
"""

from __future__ import annotations

from operator import attrgetter
from typing import Any, Literal

import numpy as np
from pydantic import (
    Field,
    StrictBool,
    field_validator,
    model_validator,
)

from urvel.scenario.badinput import Located
from urvel.scenario.damping import FORMS, Damping
from urvel.scenario.fields import (
    ANGLE_HELP,
    MAX_LAMBDA,
    MAX_STEPS,
    Configuration,
    Gain,
    Joints,
    Lambda,
    Positive,
    Time,
    ToleranceM,
    ToleranceRad,
    Weight,
    check_frame_name,
    check_name,
    weight_matrix,
)
from urvel.scenario.pickled import as_rows, from_rows
from urvel.scenario.robot import RobotSpec
from urvel.scenario.targets import JointsTarget, Strict, Target


class Simulation(Strict):
    dt: Positive = Field(default=0.002, description="[s], > 0 and ≤ duration")
    duration: Positive = Field(
        default=30.0, description=f"[s], > 0; duration / dt at most {MAX_STEPS:.0e} steps"
    )
    initial: Configuration = Field(
        default_factory=lambda: [0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0],
        description=f"[rad] the configuration at t = 0, or the name of a singular entry or joints target; {ANGLE_HELP}",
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


_WEIGHT_HELP = "[1/s] a diagonal (every entry ≥ 0) or a symmetric positive semi-definite 3x3; entries within ±1000 [1/s]; not both gains zero"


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


class Controller(Strict):
    lambda_: Lambda = Field(
        default=0.05,
        alias="lambda",
        description=f"[-] damping λ in Jᵀ(JJᵀ + 2λ²I)⁻¹, in [0, {MAX_LAMBDA:g}]; 0 is undamped",
    )
    damping: Damping = Field(
        default="constant", description=f"the singularity strategy (docs/control-law.md): {FORMS}"
    )
    weights: Weights = Field(
        default_factory=Weights, description="[1/s] the gains K_position, K_orientation on the pose error"
    )
    velocity_limit: Literal["clip", "scale"] = Field(
        default="clip",
        description="clip: each joint speed to its limit (the exercise); scale: all of them, keeping the direction",
    )
    reset_gain: Gain = Field(
        default=1.0, description="[1/s] in (0, 1000]: u = g·(q_reset − q) while reset is on"
    )
    reset_configuration: Joints | None = Field(
        default=None, description=f"[rad] q_reset, where reset drives the joints; default q = 0; {ANGLE_HELP}"
    )


class Event(Strict):
    at: Time = Field(description="[s] when the switch applies, in [0, duration)")
    target: str | None = Field(default=None, description="the goal from now on: a target or singular name")
    lambda_: Lambda | None = Field(default=None, alias="lambda", description="[-] damping λ from now on")
    weights: Weights | None = Field(default=None, description="[1/s] K_position, K_orientation from now on")
    reset: StrictBool | None = Field(
        default=None, description="true: drive the joints to reset_configuration; false: back to the goal"
    )
    velocity_limit: Literal["clip", "scale"] | None = Field(
        default=None, description="clip or scale the command at the joint speed limits from now on"
    )

    @model_validator(mode="after")
    def _does_something(self) -> Event:
        # spelled out, not all(...) over a tuple: this runs once per event (a schedule may hold thousands)
        if (
            self.target is None
            and self.lambda_ is None
            and self.weights is None
            and self.reset is None
            and self.velocity_limit is None
        ):
            raise ValueError("an event needs at least one of target, lambda, weights, reset, velocity_limit")
        return self


class Tolerance(Strict):
    position: ToleranceM = Field(
        default=1.0e-3, description="[m] ‖e_pos‖ below which a goal is reached, in (0, 10]"
    )
    orientation: ToleranceRad = Field(
        default=1.0e-2, description="[rad] θ = ‖e_ori‖ below which a goal is reached, in (0, π]"
    )


class Scenario(Strict):
    name: str = Field(
        default="scenario", description="names the output folder: letters, digits, _ - ., at most 100"
    )
    robot: RobotSpec = Field(default_factory=RobotSpec, description="the arm: a built-in model or a URDF")
    simulation: Simulation = Field(
        default_factory=Simulation, description="[s] the step dt, the duration and the initial configuration"
    )
    controller: Controller = Field(
        default_factory=Controller, description="the control law's settings (docs/control-law.md)"
    )
    targets: dict[str, Target] = Field(
        default_factory=dict,
        description="[m] goal poses of tool0 in base_link by name: {joints}, {position, rotation} or {matrix}",
    )
    singular: dict[str, Joints] = Field(
        default_factory=dict,
        description=f"[rad] singular configurations by name, usable as goals; {ANGLE_HELP}",
    )
    schedule: list[Event] = Field(
        default_factory=list,
        description="[s] the dashboard's switches: {at, target, lambda, weights, reset, velocity_limit}",
    )
    tolerance: Tolerance = Field(
        default_factory=Tolerance, description="[m], [rad] the thresholds for reached"
    )
    sweep: dict[str, Any] = Field(  # checked by `urvel sweep` (urvel.sweeps): lists, uniform, samples, seed
        default_factory=dict,
        description="axes for `urvel sweep`: a dotted path to [values] or uniform; samples, seed (docs/sweeps.md)",
    )
    urvel_version: str | None = Field(
        default=None, description="written into resolved scenarios; ignored on load"
    )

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
        self._schedule_fits()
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

    def _schedule_fits(self) -> None:
        """The first event (by index; its target before its time) that aims at an unknown goal or falls
        beyond the last step, round(at / dt) ≥ n_steps, as a Located error; column by column."""
        if not self.schedule:
            return
        names, duration = self.goal_names, self.simulation.duration
        targets = list(map(attrgetter("target"), self.schedule))
        unknown = set(targets) - set(names) - {None}
        bad_target = min((i for i, t in enumerate(targets) if t in unknown), default=len(targets))
        at = np.fromiter(map(attrgetter("at"), self.schedule), dtype=float, count=len(self.schedule))
        late = np.flatnonzero((at >= duration) | (np.rint(at / self.simulation.dt) >= self.n_steps))
        if bad_target < len(targets) and (not late.size or bad_target <= late[0]):
            target = targets[bad_target]
            raise Located(
                ("schedule", bad_target, "target"),
                f"unknown target {target[:100]!r} (known: {', '.join(names)})",
            )
        if late.size:
            i = int(late[0])
            raise Located(
                ("schedule", i, "at"), f"{self.schedule[i].at} s is beyond the duration {duration} s"
            )

    def __getstate__(self) -> dict[str, Any]:
        """Pickled with its schedule as rows (urvel.scenario.pickled): a plan takes it to the writer process."""
        state = super().__getstate__()
        return {**state, "__dict__": {**state["__dict__"], "schedule": as_rows(self.schedule, Event)}}

    def __setstate__(self, state: dict[str, Any]) -> None:
        values = state["__dict__"]
        super().__setstate__(
            {**state, "__dict__": {**values, "schedule": from_rows(values["schedule"], Event)}}
        )

    @property
    def goal_names(self) -> list[str]:
        """Everything a schedule can aim at: the targets, then the singular configurations."""
        return [*self.targets, *self.singular]

    @property
    def n_steps(self) -> int:
        return round(self.simulation.duration / self.simulation.dt)
