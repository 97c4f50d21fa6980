"""A schedule's events as the loop applies them: a Switch each, at step round(at / dt), and what the
recorders read of them all at once (the gains in force from each step on).

A schedule may hold thousands of events (a live session logs every change, an API caller may pass a
long one), so each is made cheaply, the plan's list is read once per run rather than once per chunk,
and it is pickled to the writer process as plain tuples.
"""

from __future__ import annotations

from functools import partial
from operator import attrgetter, itemgetter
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
    return switches([ev], goal_names, dt_s)[0]


_FIELDS = attrgetter("at", "target", "lambda_", "weights", "reset", "velocity_limit")


def switches(schedule: list[Event], goal_names: list[str], dt_s: float) -> tuple[Switch, ...]:
    """The schedule's switches in step order; stable: file order within a step. Made column by column
    (a schedule may hold thousands of events): step = rint(at / dt), as round() (both halves to even)."""
    if not schedule:
        return ()
    index: dict[str, int] = {}
    for i, name in enumerate(goal_names):
        index.setdefault(name, i)  # as goal_names.index: the first
    with gc_paused():  # thousands of them: urvel.scenario.bulk
        at, targets, lams, weights, resets, limits = zip(*map(_FIELDS, schedule), strict=True)
        steps = np.rint(np.divide(at, dt_s)).astype(np.int64).tolist()
        goals = [None if t is None else index[t] for t in targets]
        gains = [(None, None) if w is None else (w.K_position, w.K_orientation) for w in weights]
        K_position, K_orientation = zip(*gains, strict=True)
        scales = [None if limit is None else limit == "scale" for limit in limits]
        rows = zip(steps, goals, lams, K_position, K_orientation, resets, scales, strict=True)
        return tuple(sorted(map(partial(tuple.__new__, Switch), rows), key=itemgetter(0)))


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
