"""What ``urvel check`` learns about a plan before it runs; ``urvel.tables.check_table`` shows it.

- σ_min of J at the initial configuration and at each goal that comes from a configuration;
- each goal's distance from the shoulder (the point (0, 0, d1) of a UR arm's DH table, where the
  shoulder-lift axis meets the base axis), against the reach bound ``DH.reach_bound_m``;
- for a pose goal (a position and rotation, or a 4x4): the inverse kinematics from several fixed starts
  (``urvel.robots.ik``), σ_min at the best solution (the best-conditioned exact one), and a dry run of the
  loop itself (``urvel.simulate``) from the initial state with only that goal, for at most DRY_RUN_S of
  sim time (DRY_RUN_MAX_STEPS steps): whether the controller's own path ends there, or where it gets
  stuck.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from urvel import control
from urvel.plan import Plan
from urvel.robots import ik
from urvel.robots.kinematics import Kinematics
from urvel.simulate import Simulator

DRY_RUN_S = 20.0
DRY_RUN_MAX_STEPS = 20_000  # at a small dt the dry run covers less than DRY_RUN_S


@dataclass(frozen=True)
class DryRun:
    """The loop from the initial state toward one goal: when it got there, or what it left."""

    duration_s: float
    reached_s: float | None
    position_error_m: float  # at the end of the dry run
    orientation_error_rad: float
    sigma_min: float  # at the end


@dataclass(frozen=True)
class PoseCheck:
    """One pose goal: its inverse kinematics and the loop's own path."""

    reachable: bool  # some start ended within the scenario's tolerances
    best: ik.Solution  # the best-conditioned reachable solution, else the one closest to the goal
    sigma_min: float  # σ_min of J at best.q
    solved: int  # how many of the starts ended within the tolerances
    starts: int
    dry_run: DryRun


def shoulder_m(plan: Plan) -> np.ndarray | None:
    """The shoulder point in base_link [m]: (0, 0, d1); None for an arm without a DH table."""
    dh = plan.robot.dh
    return None if dh is None else np.array([0.0, 0.0, dh.d1])


def sigma_min_at(kin: Kinematics, q: np.ndarray) -> float:
    return float(control.sigma_min(kin.jacobian(q)))


def pose_goals(plan: Plan) -> list[int]:
    """The goals that come from a pose, not from a configuration."""
    return [g for g, q in enumerate(plan.goal_joints) if q is None]


def check_poses(plan: Plan, kin: Kinematics) -> dict[int, PoseCheck]:
    """Inverse kinematics and a dry run for every pose goal."""
    goals = pose_goals(plan)
    if not goals:
        return {}
    limits = ik.Limits(plan.q_lower, plan.q_upper)
    q_starts = ik.starts(limits, [plan.q0, *(q for q in plan.goal_joints if q is not None)])
    checks = {}
    for g, dry in zip(goals, dry_runs(plan, goals), strict=True):
        solutions = ik.solve_all(kin, plan.base_from_goal[g], q_starts, limits)
        within = [s for s in solutions if _within(plan, s.position_error_m, s.orientation_error_rad)]
        sigmas = [sigma_min_at(kin, s.q) for s in within]
        if within:
            best = within[int(np.argmax(sigmas))]
        else:
            best = min(solutions, key=lambda s: (s.position_error_m, s.orientation_error_rad))
        checks[g] = PoseCheck(
            reachable=bool(within),
            best=best,
            sigma_min=max(sigmas) if within else sigma_min_at(kin, best.q),
            solved=len(within),
            starts=len(q_starts),
            dry_run=dry,
        )
    return checks


def _within(plan: Plan, position_error_m: float, orientation_error_rad: float) -> bool:
    return position_error_m < plan.tolerance_m and orientation_error_rad < plan.tolerance_rad


def dry_runs(plan: Plan, goals: list[int]) -> list[DryRun]:
    """The loop from plan.q0 toward each goal alone, stepped together as one batch.

    The schedule's switches at t = 0 keep their λ and weights; their target and reset are dropped, so
    each run aims at its own goal from the first step.
    """
    n = max(1, min(plan.n_steps, round(DRY_RUN_S / plan.dt_s), DRY_RUN_MAX_STEPS))
    at_start = tuple(ev._replace(goal=None, reset=None) for ev in plan.events if ev.step == 0)
    plans = [replace(plan, n_steps=n, initial_goal=g, events=at_start) for g in goals]
    reached: list[float | None] = [None] * len(plans)
    last_sigma = [np.nan] * len(plans)
    sim = Simulator(plans)
    for chunks in sim:
        for i, c in enumerate(chunks):
            within = (c.position_error_m < plan.tolerance_m) & (c.orientation_error_rad < plan.tolerance_rad)
            if reached[i] is None and within.any():
                reached[i] = float(c.t_ns[int(np.argmax(within))]) / 1e9
            last_sigma[i] = float(c.sigma[-1, -1])
    return [
        DryRun(
            n * plan.dt_s,
            reached[i],
            float(np.linalg.norm(f.e_pos)),
            float(np.linalg.norm(f.e_ori)),
            last_sigma[i],
        )
        for i, f in enumerate(sim.final)
    ]
