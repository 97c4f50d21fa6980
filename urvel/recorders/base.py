"""The recorder contract. The temp-name-then-rename rule every writer follows lives in urvel.atomic."""

from __future__ import annotations

from typing import Protocol

from urvel.plan import Plan
from urvel.streams import Chunk, Final


class Recorder(Protocol):
    """Built as ``Recorder(plan, path)``; then ``write`` per chunk, then ``close`` once (or ``abort``).

    ``plan`` may be replaced before ``close`` by the run as it happened: a live session starts from its
    scenario without a schedule and ends with the changes made on its page as schedule events, and its
    real length (same robot, goals and tolerances). What ``close`` writes about the plan comes from it.
    """

    plan: Plan

    def write(self, chunk: Chunk) -> None: ...

    def close(self, final: Final | None) -> None:
        """Finish the file and move it to its final name. ``final`` is None for an interrupted run."""

    def abort(self) -> None:
        """Drop the partial file (a run that failed)."""
