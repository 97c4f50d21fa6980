"""Angles beyond a full turn: valid, but most often degrees written without ``deg`` (``rpy: [180, 0, 0]``
is 180 rad). ``large_angles`` finds them in a validated scenario, so the command line can warn.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from urvel.scenario.models import Scenario
from urvel.scenario.targets import JointsTarget, PoseTarget

FULL_TURN_RAD = 2 * math.pi


def _angles(s: Scenario) -> Iterable[tuple[str, float]]:
    """(key path, value [rad]) of every angle in the scenario, in file order."""
    if isinstance(s.simulation.initial, list):
        yield from ((f"simulation.initial.{i}", v) for i, v in enumerate(s.simulation.initial))
    for name, t in s.targets.items():
        if isinstance(t, JointsTarget):
            yield from ((f"targets.{name}.joints.{i}", v) for i, v in enumerate(t.joints))
        elif isinstance(t, PoseTarget):
            r, key = t.rotation, f"targets.{name}.rotation"
            if r.rpy is not None:
                yield from ((f"{key}.rpy.{i}", v) for i, v in enumerate(r.rpy))
            if r.axis_angle is not None:
                yield f"{key}.axis_angle.angle", r.axis_angle.angle
            for i, (_, v) in enumerate(r.sequence or ()):
                yield f"{key}.sequence.{i}.1", v
    for name, q in s.singular.items():
        yield from ((f"singular.{name}.{i}", v) for i, v in enumerate(q))
    for i, v in enumerate(s.controller.reset_configuration or ()):
        yield f"controller.reset_configuration.{i}", v


def large_angles(s: Scenario) -> list[tuple[str, float]]:
    """(key path, value) of each angle whose magnitude exceeds 2π (joint position limits are not angles
    to reach, and are left out)."""
    return [(key, v) for key, v in _angles(s) if abs(v) > FULL_TURN_RAD]


def large_angle_warning(s: Scenario, file: str) -> str | None:
    """One line about the angles beyond 2π, or None."""
    found = large_angles(s)
    if not found:
        return None
    key, v = found[0]
    more = f" (and {len(found) - 1} more: {', '.join(k for k, _ in found[1:4])}{', …' if len(found) > 4 else ''})"
    return (
        f"warning: {file}: {key}: {v:g} rad is more than a full turn (2π); if you meant degrees, write "
        f"{v:g}deg{more if len(found) > 1 else ''}"
    )
