"""What the dashboard may change, checked as scenario input is, and the session's log as a scenario.

A change to the controller (``target``, ``lambda``, ``K_position``, ``K_orientation``,
``velocity_limit``, ``reset``) becomes a schedule event, validated by the scenario's own rules; a
refused one raises ChangeRefused with a one-line reason for the page, and nothing changes. The
session's controls (``speed``, ``pause``, ``stop``) change how it is run, not what it computes, so they
are not logged. At the end, the log of applied events, each at its step, and the steps reached make
the session an ordinary scenario: run again, it gives the same numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from urvel.plan import Plan, Switch, switch_of
from urvel.scenario import Event, Scenario, ScenarioError, Weights, validate, validate_event

SPEED_MIN, SPEED_MAX = 0.1, 100.0  # the simulation's speed against the wall clock
CONTROLLER = ("target", "lambda", "K_position", "K_orientation", "velocity_limit", "reset")
SESSION = ("speed", "pause", "stop")


class ChangeRefused(ValueError):
    """A change from the page that the scenario's rules refuse: str(exc) says why, in one line."""


@dataclass(frozen=True)
class Logged:
    """An applied change: the event as a scenario holds it, and the switch the loop applied."""

    step: int
    event: Event
    switch: Switch


def gain_scalar(K: np.ndarray) -> float:
    """The slider's value for a gain matrix: c for c·I, else trace/3."""
    return float(np.trace(K) / 3.0)


def event_for(control: str, value: Any, weights: Weights, goal_names: list[str]) -> Event:
    """The schedule event (at 0; the session sets its time) for one control's new value.

    ``weights``: the gains in force, so that changing one gain keeps the other.
    """
    data: dict[str, Any]
    if control == "target":
        if value not in goal_names:
            raise ChangeRefused(
                f"target: unknown target {str(value)[:100]!r} (known: {', '.join(goal_names)})"
            )
        data = {"target": value}
    elif control in ("K_position", "K_orientation"):
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise ChangeRefused(f"{control}: expected a finite number, got {str(value)[:40]!r}")
        gains = weights.model_dump()
        gains["position" if control == "K_position" else "orientation"] = [float(value)] * 3
        data = {"weights": gains}
    elif control in ("lambda", "velocity_limit", "reset"):
        data = {control: value}
    else:
        raise ChangeRefused(f"{control}: not a control (known: {', '.join(CONTROLLER + SESSION)})")
    try:
        return validate_event({"at": 0.0, **data}, "dashboard")
    except ScenarioError as exc:
        raise ChangeRefused(f"{control} = {str(value)[:40]} refused: {exc.what}") from None


def speed_of(value: Any) -> float | None:
    """The speed factor in [0.1, 100], or None for "max" (as fast as the loop can)."""
    if value == "max":
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ChangeRefused(f"speed: expected a number in [{SPEED_MIN:g}, {SPEED_MAX:g}] or 'max'")
    if not SPEED_MIN <= value <= SPEED_MAX:
        raise ChangeRefused(f"speed: {value:g} is outside [{SPEED_MIN:g}, {SPEED_MAX:g}] (or 'max')")
    return float(value)


def time_of_step(k: int, dt_s: float) -> float:
    """The time that a schedule reads back as step k (round(t / dt) = k)."""
    t = k * dt_s
    assert round(t / dt_s) == k, (k, dt_s)
    return t


def logged(event: Event, step: int, plan: Plan) -> Logged:
    """The event at its step, and the switch it makes (the same as the scenario's schedule makes)."""
    timed = event.model_copy(update={"at": time_of_step(step, plan.dt_s)})
    sw = switch_of(timed, list(plan.goal_names), plan.dt_s)
    assert sw.step == step
    return Logged(step, timed, sw)


def session_scenario(scenario: Scenario, log: list[Logged], steps: int) -> Scenario:
    """The session as a scenario: its start, every applied change at its step, ``steps`` steps long."""
    dt = scenario.simulation.dt
    data = scenario.model_dump(by_alias=True, exclude_none=True)
    data["simulation"]["duration"] = time_of_step(steps, dt)
    data["schedule"] = [
        ev.event.model_dump(by_alias=True, exclude_none=True) for ev in log if ev.step < steps
    ]
    data.pop("urvel_version", None)
    return validate(data, "<live session>")
