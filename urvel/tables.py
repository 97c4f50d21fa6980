"""Rich tables for the terminal: a run's result, a scenario check, the robot registry."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from urvel import control
from urvel.plan import Plan
from urvel.robots import REGISTRY, load_robot
from urvel.robots.kinematics import Kinematics
from urvel.rotations import rpy_from_matrix

console = Console()
NEAR_SINGULAR_SIGMA = 0.02  # σ_min below this at a goal configuration earns a warning


def _s(value: float | None, unit: str = "s") -> str:
    return "–" if value is None else f"{value:.3f} {unit}"


def run_table(summary: dict, out_dir: Path) -> None:
    """What a run did: each target and when it was reached, then the headline numbers.

    The numbers are the metrics with a ``run_label`` in ``urvel.analysis.metrics``, each with its unit.
    """
    from urvel.analysis.metrics import run_rows

    t = Table(
        title=f"{summary['name']} on {summary['robot']}: {summary['steps']} steps", title_justify="left"
    )
    t.add_column("target")
    t.add_column("active from", justify="right")
    t.add_column("reached at", justify="right")
    t.add_column("time to reach", justify="right")
    for seg in summary["segments"]:
        reached = seg["reached_s"] is not None
        t.add_row(
            seg["target"],
            _s(seg["start_s"]),
            _s(seg["reached_s"]) if reached else "[yellow]not reached[/]",
            _s(seg["time_to_reach_s"]),
        )
    console.print(t)
    m = Table(show_header=False, box=None, padding=(0, 2))
    rows: list[list[str]] = []  # [label, value]; a metric with run_join continues the row above
    for metric in run_rows():
        label = metric.run_label
        assert label is not None  # run_rows() keeps only the metrics with one
        value = format(summary[metric.key], metric.run_fmt) + (f" {metric.unit}" if metric.unit else "")
        if metric.run_join is not None and rows:
            rows[-1][0] += metric.run_join + label
            rows[-1][1] += metric.run_join + value
        else:
            rows.append([label, value])
    wall_s = summary["wall_time_s"]
    rows.append(["wall time", f"{wall_s:.2f} s ({summary['steps'] / max(wall_s, 1e-9):,.0f} steps/s)"])
    rows.append(["written to", str(out_dir)])
    for k, v in rows:
        m.add_row(k, v)
    console.print(m)


def check_table(plan: Plan) -> None:
    """Each goal's pose; σ_min where it comes from a configuration; warnings for singular or far goals."""
    kin = Kinematics(plan.robot)
    dh = plan.robot.dh  # None for an arm from a URDF file, even one named after a registry model
    reach = None if dh is None else robot_reach_m(plan.robot.name)
    t = Table(
        title=f"{plan.scenario.name}: {plan.robot.name}, {plan.n_steps} steps of {plan.dt_s} s",
        title_justify="left",
    )
    for col in ("goal", "position [m]", "rpy [rad]", "σ_min", "note"):
        t.add_column(col)
    warnings = []
    for g, name in enumerate(plan.goal_names):
        T = plan.base_from_goal[g]
        q = plan.goal_joints[g]
        sigma_min = None if q is None else float(control.sigma_min(kin.jacobian(q)))
        note = "singular (declared)" if plan.goal_is_singular[g] else ""
        if sigma_min is not None and sigma_min < NEAR_SINGULAR_SIGMA and not plan.goal_is_singular[g]:
            note = "[red]singular[/]" if sigma_min < 1e-6 else "[yellow]near-singular[/]"
            warnings.append(
                f"{name}: σ_min = {sigma_min:.2e} at its configuration ({note.split(']')[1][:-2]})"
            )
        if dh is not None and reach is not None and np.linalg.norm(T[:3, 3] - [0, 0, dh.d1]) > reach:
            note = "[red]beyond reach[/]"
            warnings.append(
                f"{name}: {np.linalg.norm(T[:3, 3]):.3f} m from the base, beyond the reach {reach:.3f} m"
            )
        t.add_row(
            name,
            " ".join(f"{v:+.4f}" for v in T[:3, 3]),
            " ".join(f"{v:+.4f}" for v in rpy_from_matrix(T[:3, :3])),
            "–" if sigma_min is None else f"{sigma_min:.3e}",
            note,
        )
    console.print(t)
    for i, ev in enumerate(plan.scenario.schedule):
        goal = plan.goal_names.index(ev.target) if ev.target is not None else None
        if goal is not None and plan.goal_is_singular[goal]:
            warnings.append(f"schedule.{i} at {ev.at} s aims at {ev.target}, a singular configuration")
    for w in warnings:
        console.print(f"[yellow]warning[/]: {w}")
    if not warnings:
        console.print("ok: no singular or unreachable targets")


def robot_reach_m(name: str) -> float | None:
    """An upper bound on the tool0 distance from the shoulder: the sum of the link lengths [m]."""
    entry = REGISTRY.get(name)
    if entry is None:
        return None
    d = entry.dh
    return abs(d.a2) + abs(d.a3) + d.d4 + d.d5 + d.d6


def _limit(lower: float, upper: float) -> str:
    """±2.00, [-1.00, 2.00], or "none" for a joint that turns without limit."""
    if np.isinf(lower) and np.isinf(upper):
        return "none"
    return f"±{upper:.2f}" if lower == -upper else f"[{lower:.2f}, {upper:.2f}]"


def robots_table() -> None:
    t = Table(title="robots", title_justify="left")
    for col in ("model", "source", "reach [m]", "max speed [rad/s]", "position limits [rad]"):
        t.add_column(col)
    for name, entry in REGISTRY.items():
        robot = load_robot(name)
        t.add_row(
            name,
            "example-robot-data URDF" if entry.source != "dh" else "UR DH table",
            f"{robot_reach_m(name):.3f}",
            " ".join(f"{v:.2f}" for v in robot.velocity_limit_rad_s),
            " ".join(
                _limit(lo, hi)
                for lo, hi in zip(robot.position_lower_rad, robot.position_upper_rad, strict=True)
            ),
        )
    console.print(t)
    console.print("any other arm: robot: {urdf: path, base_frame: base_link, tool_frame: tool0}")
