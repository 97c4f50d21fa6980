"""summary.json: the run's headline numbers, reduced chunk by chunk.

The numbers and how each is computed are the table of ``urvel.analysis.metrics``; this recorder folds
the chunks with it, splits the run into per-target segments, and writes the file.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from urvel import __version__
from urvel.analysis import metrics
from urvel.atomic import discard, temp_path, write_text_atomic
from urvel.plan import Plan
from urvel.streams import Chunk, Final


class SummaryRecorder:
    """Folds chunks into the metrics' totals and per-target segments; ``close`` writes summary.json."""

    def __init__(self, plan: Plan, path: Path):
        self.plan, self.path = plan, path
        self.steps = 0
        self.folds = metrics.folds()
        self.totals = metrics.start(self.folds)
        self.segments: list[dict] = []
        self.last: Chunk | None = None
        self.wall_time_s = 0.0

    def write(self, c: Chunk) -> None:
        p = self.plan
        self.steps += len(c)
        metrics.fold(self.totals, self.folds, c)
        within = (c.position_error_m < p.tolerance_m) & (c.orientation_error_rad < p.tolerance_rad) & ~c.reset
        # Split the chunk where the active goal changes; a goal carried over from the last chunk continues.
        starts = np.flatnonzero(
            np.diff(c.goal, prepend=-1 if not self.segments else self.segments[-1]["_goal"])
        )
        bounds = [*starts.tolist(), len(c)]
        if not starts.size or starts[0] != 0:
            bounds.insert(0, 0)
        for a, b in zip(bounds[:-1], bounds[1:], strict=True):
            if a in starts:
                g = int(c.goal[a])
                self.segments.append(
                    {"target": p.goal_names[g], "start_s": c.t_ns[a] / 1e9, "reached_s": None, "_goal": g}
                )
            seg = self.segments[-1]
            if seg["reached_s"] is None and within[a:b].any():
                seg["reached_s"] = c.t_ns[a + int(np.argmax(within[a:b]))] / 1e9
        self.last = c

    def _end(self, final: Final | None) -> Final:
        """The state the final errors are measured at: q_N, or the last sample of an interrupted run."""
        if final is not None:
            return final
        c = self.last
        if c is not None:
            return Final(self.steps, c.q[-1], c.tool_xyzquat[-1], c.e_pos[-1], c.e_ori[-1], int(c.goal[-1]))
        nan = np.full(3, np.nan)
        return Final(0, nan, np.full(7, np.nan), nan, nan, -1)

    def result(self, final: Final | None) -> dict:
        p = self.plan
        segments = [
            {
                "target": s["target"],
                "start_s": s["start_s"],
                "reached_s": s["reached_s"],
                "time_to_reach_s": None if s["reached_s"] is None else s["reached_s"] - s["start_s"],
            }
            for s in self.segments
        ]
        run = metrics.RunState(p, self.steps, final is not None, self._end(final), self.totals, segments)
        return {
            "name": p.scenario.name,
            "robot": p.robot.name,
            "urvel_version": __version__,
            **metrics.values(run),
            "segments": segments,
            "wall_time_s": self.wall_time_s,
        }

    def close(self, final: Final | None) -> None:
        write_text_atomic(
            self.path, json.dumps(_strict_json(self.result(final)), indent=2, allow_nan=False) + "\n"
        )

    def abort(self) -> None:
        discard(temp_path(self.path))


def _strict_json(value: object) -> object:
    """inf and NaN are not JSON: write them as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _strict_json(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_strict_json(v) for v in value]
    return value
