"""Resolve a validated Scenario into a Plan: the robot, goal poses and controller settings as arrays.

This is where a scenario meets its robot: joint counts, frames, the URDF and the joint limits are
checked here, and every goal pose is computed once, so that bad input fails before any output exists.
The simulation then reads only plain arrays.
"""

from __future__ import annotations

import pickle
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from urvel.robots import FrameNotFound, Robot, load_robot, load_urdf_robot
from urvel.robots.kinematics import Kinematics
from urvel.robots.urdf_text import urdf_with_limits
from urvel.rotations import (
    matrix_about,
    matrix_from_axis_angle,
    matrix_from_quat_wxyz,
    matrix_from_rpy,
    quat_wxyz_from_matrix,
)
from urvel.scenario import JointsTarget, MatrixTarget, PoseTarget, Rotation, Scenario, ScenarioError, dump
from urvel.scenario.damping import Strategy, strategy
from urvel.switches import GainChanges, Switch, as_rows, from_rows, gain_changes, switch_of, switches

# Switch and switch_of live in urvel.switches; the loop and the live session import them from here
__all__ = ["Plan", "Switch", "build_plan", "build_robot", "rotation_matrix", "switch_of"]


@dataclass(frozen=True)
class Plan:
    """Everything one run needs, as plain arrays (no pydantic past this point)."""

    scenario: Scenario
    robot: Robot
    dt_s: float
    n_steps: int
    q0: np.ndarray  # (nv,) [rad]
    goal_names: tuple[str, ...]  # targets, then singular configurations
    goal_is_singular: tuple[bool, ...]
    goal_joints: tuple[np.ndarray | None, ...]  # the configuration a goal came from, if any
    base_from_goal: np.ndarray  # (G, 4, 4)
    goal_quat_wxyz: np.ndarray  # (G, 4)
    initial_goal: int
    events: tuple[Switch, ...]  # in step order, then file order
    lam: float
    damping: Strategy  # controller.damping, plain
    K_position: np.ndarray  # (3, 3)
    K_orientation: np.ndarray  # (3, 3)
    scale_limit: bool  # velocity_limit: scale (else clip)
    v_max_rad_s: np.ndarray  # (nv,)
    reset_gain_per_s: float
    q_reset: np.ndarray  # (nv,)
    q_lower: np.ndarray  # (nv,), -inf for a joint without limit
    q_upper: np.ndarray  # (nv,), +inf for a joint without limit
    tolerance_m: float
    tolerance_rad: float
    robot_description: str  # the robot's URDF with the limits above, for the recordings

    @property
    def nv(self) -> int:
        return self.robot.nv

    @property
    def adaptive(self) -> tuple[float, float] | None:
        """(λ_max, σ threshold ε) of adaptive damping, else None."""
        d = self.damping
        return (d.lam_max, d.sigma_threshold) if d.kind == "adaptive" else None

    @cached_property
    def scenario_yaml(self) -> str:
        """The resolved scenario as scenario.yaml holds it (urvel.scenario.dump), made once per plan."""
        return dump(self.scenario)

    @cached_property
    def gains(self) -> GainChanges:
        """The weights in force from each weights event on (urvel.switches), found once per plan."""
        return gain_changes(self.events, self.K_position, self.K_orientation)

    @cached_property
    def name(self) -> str:
        return self.scenario.name

    def __getstate__(self) -> dict:
        """To the writer process, which reads the scenario's name and text, not the scenario: they travel
        made, the scenario pickled apart, unpickled where it is read (``__getattr__``; a long schedule's
        Event models took the writer 50 ms to remake). The switches as plain tuples."""
        state = {**self.__dict__, "events": as_rows(self.events), "name": self.name}
        state["scenario_yaml"] = self.scenario_yaml
        if self._PICKLED not in state:  # (else an unpickled plan's, never read)
            state[self._PICKLED] = pickle.dumps(state.pop("scenario"), protocol=pickle.HIGHEST_PROTOCOL)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state, events=from_rows(state["events"]))

    _PICKLED = "_scenario_pickle"  # an unpickled plan's scenario, until it is read

    def __getattr__(self, attr: str) -> Any:
        """Only for what the instance lacks: an unpickled plan's scenario, unpickled when first read.

        Python also lands here when a property's body raised AttributeError: that property is then run
        a second time, so that its own error is raised, not "no attribute"."""
        if attr == "scenario" and self._PICKLED in self.__dict__:
            scenario = self.__dict__["scenario"] = pickle.loads(self.__dict__.pop(self._PICKLED))
            return scenario
        descriptor = next((k.__dict__[attr] for k in type(self).__mro__ if attr in k.__dict__), None)
        if hasattr(type(descriptor), "__get__"):
            return descriptor.__get__(self, type(self))  # type: ignore[union-attr]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {attr!r}")


def build_robot(scenario: Scenario, file: str, base_dir: Path) -> Robot:
    """The scenario's robot with its base and tool frames; ScenarioError on a bad URDF or frame."""
    spec = scenario.robot
    try:
        if spec.model is not None:
            return load_robot(spec.model, spec.base_frame, spec.tool_frame)
    except ValueError as exc:  # FrameNotFound, or a base frame that is not fixed to the root
        key, _, what = str(exc).partition(": ")
        raise ScenarioError(file, key, what) from None
    assert spec.urdf is not None  # RobotSpec holds a model or a URDF
    path = Path(spec.urdf) if Path(spec.urdf).is_absolute() else base_dir / spec.urdf
    if not path.is_file():
        raise ScenarioError(file, "robot.urdf", f"file not found: {path}")
    try:
        return load_urdf_robot(path.resolve(), spec.base_frame, spec.tool_frame)
    except FrameNotFound as exc:
        key, _, what = str(exc).partition(": ")
        raise ScenarioError(file, key, what) from None
    except ValueError as exc:
        key, _, what = str(exc).partition(": ")
        if key == "robot.base_frame":
            raise ScenarioError(file, key, what) from None
        raise ScenarioError(file, "robot.urdf", f"{path.name}: {exc}") from None
    except RuntimeError as exc:
        raise ScenarioError(file, "robot.urdf", f"{path.name}: cannot load: {exc}") from None


def rotation_matrix(rot: Rotation) -> np.ndarray:
    if rot.rpy is not None:
        return matrix_from_rpy(*rot.rpy)
    if rot.quaternion is not None:
        return matrix_from_quat_wxyz(np.asarray(rot.quaternion))
    if rot.axis_angle is not None:
        return matrix_from_axis_angle(np.asarray(rot.axis_angle.axis), rot.axis_angle.angle)
    if rot.matrix is not None:
        return np.asarray(rot.matrix, dtype=float)
    R = np.eye(3)
    for axis, angle in rot.sequence or ():
        R = R @ matrix_about(axis, angle)
    return R


def _joints(values: list[float], nv: int, file: str, key: str) -> np.ndarray:
    if len(values) != nv:
        raise ScenarioError(file, key, f"expected {nv} joint angles, got {len(values)}")
    return np.asarray(values, dtype=float)


def _per_joint(value: float | list[float] | None, default: np.ndarray, file: str, key: str) -> np.ndarray:
    if value is None:
        return default.copy()
    if isinstance(value, list):
        return _joints(value, len(default), file, key)
    return np.full(len(default), float(value))


def _unit(robot: Robot, i: int) -> str:
    """[m] for a prismatic joint, [rad] for a revolute one."""
    return "m" if robot.model.joints[i + 1].shortname().startswith("JointModelP") else "rad"


def _check_within(q: np.ndarray, lower: np.ndarray, upper: np.ndarray, robot: Robot, file: str, key: str):
    """ScenarioError naming the first joint of q outside [lower, upper]: the loop would clamp it at once."""
    for i in np.flatnonzero((q < lower) | (q > upper))[:1]:
        what = f"joint {i + 1} ({robot.joint_names[i]}) = {q[i]:.3f} {_unit(robot, int(i))} is outside its limits"
        raise ScenarioError(file, key, f"{what} [{lower[i]:.3f}, {upper[i]:.3f}]")


def _check_speeds(v_max: np.ndarray, robot: Robot, given: bool, file: str) -> None:
    """Every joint needs a finite, positive speed limit: the clip and the scaling divide by it."""
    for i in np.flatnonzero(~np.isfinite(v_max) | (v_max <= 0))[:1]:
        where = "" if given else " in the URDF: give one here"
        what = f"joint {i + 1} ({robot.joint_names[i]}) has no usable speed limit ({v_max[i]}){where}"
        raise ScenarioError(file, "robot.joint_velocity_limit", what)


def build_plan(scenario: Scenario, file: str = "<scenario>", base_dir: Path = Path(".")) -> Plan:
    """Resolve a scenario against its robot; raise ScenarioError (file, key path) on what only the robot knows."""
    robot = build_robot(scenario, file, base_dir)
    nv = robot.nv
    kin = Kinematics(robot)

    frames = {f.name for f in robot.model.frames}
    for section, table in (("targets", scenario.targets), ("singular", scenario.singular)):
        for name in table:
            if name in frames:  # it would give that frame a second parent in /tf
                raise ScenarioError(
                    file, f"{section}.{name}", f"name {name!r} is already a frame of {robot.name}"
                )

    names: list[str] = []
    singular: list[bool] = []
    joints: list[np.ndarray | None] = []  # None for a pose target
    poses: list[np.ndarray] = []
    for name, target in scenario.targets.items():
        if isinstance(target, JointsTarget):
            q = _joints(target.joints, nv, file, f"targets.{name}.joints")
            pose = kin.pose(q)
        elif isinstance(target, PoseTarget):
            q, pose = None, np.eye(4)
            pose[:3, :3] = rotation_matrix(target.rotation)
            pose[:3, 3] = target.position
        else:
            assert isinstance(target, MatrixTarget)
            q, pose = None, np.asarray(target.matrix, dtype=float)
        names.append(name)
        singular.append(False)
        joints.append(q)
        poses.append(pose)
    for name, values in scenario.singular.items():
        q = _joints(values, nv, file, f"singular.{name}")
        names.append(name)
        singular.append(True)
        joints.append(q)
        poses.append(kin.pose(q))
    base_from_goal = np.asarray(poses)

    initial = scenario.simulation.initial
    if isinstance(initial, str):
        q_named = joints[names.index(initial)]
        assert q_named is not None  # the scenario checks that initial names joints, not a pose
        q0 = q_named.copy()
    else:
        q0 = _joints(initial, nv, file, "simulation.initial")

    n_steps = scenario.n_steps
    dt = scenario.simulation.dt
    events = switches(scenario.schedule, names, dt)

    c = scenario.controller
    spec = scenario.robot
    v_max = _per_joint(
        spec.joint_velocity_limit, robot.velocity_limit_rad_s, file, "robot.joint_velocity_limit"
    )
    q_lower, q_upper = robot.position_lower_rad.copy(), robot.position_upper_rad.copy()
    if spec.joint_position_limits is not None:
        q_lower = _joints(spec.joint_position_limits.lower, nv, file, "robot.joint_position_limits.lower")
        q_upper = _joints(spec.joint_position_limits.upper, nv, file, "robot.joint_position_limits.upper")
        if np.any(q_lower >= q_upper):
            what = "every lower limit must be below its upper"
            raise ScenarioError(file, "robot.joint_position_limits", what)
    _check_speeds(v_max, robot, spec.joint_velocity_limit is not None, file)
    q_reset = np.zeros(nv)
    if c.reset_configuration is not None:
        q_reset = _joints(c.reset_configuration, nv, file, "controller.reset_configuration")
    for name, q, is_singular in zip(names, joints, singular, strict=True):
        if q is not None:
            key = f"singular.{name}" if is_singular else f"targets.{name}.joints"
            _check_within(q, q_lower, q_upper, robot, file, key)
    _check_within(q0, q_lower, q_upper, robot, file, "simulation.initial")
    if c.reset_configuration is not None or any(ev.reset for ev in scenario.schedule):
        _check_within(q_reset, q_lower, q_upper, robot, file, "controller.reset_configuration")
    K_position, K_orientation = c.weights.K_position, c.weights.K_orientation
    return Plan(
        scenario=scenario,
        robot=robot,
        dt_s=dt,
        n_steps=n_steps,
        q0=q0,
        goal_names=tuple(names),
        goal_is_singular=tuple(singular),
        goal_joints=tuple(joints),
        base_from_goal=base_from_goal,
        goal_quat_wxyz=np.array([quat_wxyz_from_matrix(T[:3, :3]) for T in base_from_goal]),
        initial_goal=0,  # the first target (or singular configuration) until the schedule says otherwise
        events=events,
        lam=c.lambda_,
        damping=strategy(c.damping),
        K_position=K_position,
        K_orientation=K_orientation,
        scale_limit=c.velocity_limit == "scale",
        v_max_rad_s=v_max,
        reset_gain_per_s=c.reset_gain,
        q_reset=q_reset,
        q_lower=q_lower,
        q_upper=q_upper,
        tolerance_m=scenario.tolerance.position,
        tolerance_rad=scenario.tolerance.orientation,
        # urdf_with_limits takes arrays, but says Sequence[float]: drop this ignore when it says so
        robot_description=urdf_with_limits(robot.urdf_text, robot.joint_names, q_lower, q_upper, v_max),
    )
