"""Inverse kinematics of the tool frame: damped Gauss-Newton on the SE(3) error, from several starts.

For a goal pose G = base_from_goal and a start q, each iteration takes the tool's pose T(q) relative to the
goal, its error e = log6(G⁻¹·T) = [v; ω] (in the tool frame), and the error's Jacobian
J_e = Jlog6(G⁻¹·T) · J_local(q), then steps

    q ← clip(q − J_eᵀ (J_e J_eᵀ + μ I)⁻¹ e, lower, upper)

until ‖e‖ < 1e-10 or ITERATIONS have run. The starts are deterministic: the given ones, then a fixed
pseudo-random set within the joint limits (at most ±π), so the same goal gives the same answer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from urvel.robots.kinematics import Kinematics, seeded_configurations

ITERATIONS = 150
DAMPING = 1e-6  # μ: keeps the step finite at a singular J_e, small enough not to slow convergence
CONVERGED = 1e-10  # ‖e‖, in m and rad
MAX_STEP_RAD = 0.5  # the largest joint change of one iteration
RANDOM_STARTS = 14
SEED = 0


@dataclass(frozen=True)
class Solution:
    """Where one start ended: its configuration and the pose error left there."""

    q: np.ndarray  # (nv,) [rad]
    position_error_m: float
    orientation_error_rad: float


@dataclass(frozen=True)
class Limits:
    """Joint position limits [rad] (nv,), ±inf for a joint that turns without limit."""

    lower: np.ndarray
    upper: np.ndarray


def starts(limits: Limits, given: list[np.ndarray], count: int = RANDOM_STARTS) -> list[np.ndarray]:
    """The given starts, then ``count`` fixed pseudo-random ones within the limits (clipped to ±π)."""
    drawn = seeded_configurations(limits.lower, limits.upper, count, SEED)
    return [np.asarray(q, dtype=float) for q in given] + list(drawn)


def solve(kin: Kinematics, base_from_goal: np.ndarray, q_start: np.ndarray, limits: Limits) -> Solution:
    """One damped Gauss-Newton descent from q_start (see the module's docstring)."""
    model, data, tool = kin.model, kin.data, kin.tool_id
    lower, upper = limits.lower, limits.upper
    world_from_goal = kin.base_from_world.inverse() * pin.SE3(base_from_goal)
    goal_from_world = world_from_goal.inverse()
    q = np.clip(np.asarray(q_start, dtype=float), lower, upper)
    for _ in range(ITERATIONS):
        pin.computeJointJacobians(model, data, q)  # also the joint placements
        goal_from_tool = goal_from_world * pin.updateFramePlacement(model, data, tool)
        J = pin.getFrameJacobian(model, data, tool, pin.LOCAL)
        e = pin.log6(goal_from_tool).vector
        if np.linalg.norm(e) < CONVERGED:
            break
        Je = pin.Jlog6(goal_from_tool) @ J
        step = Je.T @ np.linalg.solve(Je @ Je.T + DAMPING * np.eye(6), e)
        # a long step (far from the goal, or near a singularity) is shortened: Newton's model holds locally
        q = np.clip(q - step * min(1.0, MAX_STEP_RAD / np.abs(step).max()), lower, upper)
    pin.framesForwardKinematics(model, data, q)
    goal_from_tool = goal_from_world * data.oMf[tool]
    return Solution(
        q,
        float(np.linalg.norm(goal_from_tool.translation)),
        float(np.linalg.norm(pin.log3(goal_from_tool.rotation))),
    )


def solve_all(
    kin: Kinematics, base_from_goal: np.ndarray, q_starts: list[np.ndarray], limits: Limits
) -> list[Solution]:
    """One Solution per start, in the starts' order."""
    return [solve(kin, base_from_goal, q, limits) for q in q_starts]
