"""A schedule's events as the loop applies them: a Switch each, at step round(at / dt), and what the
recorders read of them all at once (the gains in force from each step on).

A schedule may hold thousands of events (a live session logs every change, an API caller may pass a
long one), so each is made cheaply, the plan's list is read once per run rather than once per chunk,
and it is pickled to the writer process as plain tuples.
"""

from __future__ import annotations

from functools import partial
from operator import itemgetter
from typing import NamedTuple

import numpy as np

from urvel.scenario import Event
from urvel.scenario.bulk import gc_paused


class Switch(NamedTuple):
    """A schedule switch, resolved: None means 'leave as it is'. A NamedTuple, not a frozen dataclass:
    as immutable, five times quicker to make."""

    step: int
    goal: int | None
    lam: float | None
    K_position: np.ndarray | None
    K_orientation: np.ndarray | None
    reset: bool | None
    scale_limit: bool | None = None  # velocity_limit: scale (True) or clip (False)


def switch_of(ev: Event, goal_names: list[str], dt_s: float) -> Switch:
    """A schedule event as the loop applies it, at step round(at / dt)."""
    weights, target, limit = ev.weights, ev.target, ev.velocity_limit
    K = (weights.K_position, weights.K_orientation) if weights is not None else (None, None)
    goal = goal_names.index(target) if target is not None else None
    scale = None if limit is None else limit == "scale"
    return Switch(round(ev.at / dt_s), goal, ev.lambda_, K[0], K[1], ev.reset, scale)


def switches(schedule: list[Event], goal_names: list[str], dt_s: float) -> tuple[Switch, ...]:
    """The schedule's switches in step order; stable: file order within a step."""
    with gc_paused():  # thousands of them: urvel.scenario.bulk
        return tuple(sorted((switch_of(ev, goal_names, dt_s) for ev in schedule), key=itemgetter(0)))


def as_rows(events: tuple[Switch, ...]) -> list[tuple]:
    """The switches as plain tuples, which pickle writes in C (a NamedTuple goes through Python)."""
    return [tuple(sw) for sw in events]


def from_rows(rows: list[tuple]) -> tuple[Switch, ...]:
    with gc_paused():  # tuple.__new__ made in C, not by Switch._make's Python
        return tuple(map(partial(tuple.__new__, Switch), rows))


class GainChanges(NamedTuple):
    """The weights in force: set k (K_position[k], K_orientation[k]) from step ``steps[k - 1]`` on; set 0
    is the scenario's."""

    steps: np.ndarray  # (C,) float, the steps of the events that set weights, ascending
    K_position: np.ndarray  # (C + 1, 3, 3)
    K_orientation: np.ndarray  # (C + 1, 3, 3)


def gain_changes(
    events: tuple[Switch, ...], K_position: np.ndarray, K_orientation: np.ndarray
) -> GainChanges:
    """The gain sets of a plan's switches, its own (``K_position``, ``K_orientation``) first."""
    steps, Kp, Ko = [], [K_position], [K_orientation]
    for ev in events:
        if ev.K_position is not None and ev.K_orientation is not None:  # an event sets both
            steps.append(ev.step)
            Kp.append(ev.K_position)
            Ko.append(ev.K_orientation)
    return GainChanges(np.array(steps, dtype=float), np.stack(Kp), np.stack(Ko))
