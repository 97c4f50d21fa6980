"""summary.json: the run's headline numbers, reduced chunk by chunk (SPEC §6)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from urvel import __version__
from urvel.plan import Plan
from urvel.recorders.base import commit, temp_path
from urvel.streams import Chunk, Final


class SummaryRecorder:
    """Folds chunks into extrema, counts and per-target segments; ``close`` writes summary.json."""

    def __init__(self, plan: Plan, path: Path):
        self.plan, self.path = plan, path
        self.steps = 0
        self.max_speed = 0.0
        self.saturated = self.limit_hits = self.fallbacks = 0
        self.min_w = self.min_w_position = self.min_w_orientation = self.min_sigma = math.inf
        self.max_kappa = 0.0
        self.segments: list[dict] = []
        self.last: Chunk | None = None
        self.wall_time_s = 0.0

    def write(self, c: Chunk) -> None:
        p = self.plan
        self.steps += len(c)
        self.max_speed = max(self.max_speed, float(np.abs(c.qd).max()))
        self.saturated += int(c.saturated.sum())
        self.limit_hits += int(c.limit_hits.sum())
        self.fallbacks += int(c.fallback.sum())
        self.min_w = min(self.min_w, float(c.w.min()))
        self.min_w_position = min(self.min_w_position, float(c.w_position.min()))
        self.min_w_orientation = min(self.min_w_orientation, float(c.w_orientation.min()))
        self.min_sigma = min(self.min_sigma, float(c.sigma[:, -1].min()))
        self.max_kappa = max(self.max_kappa, float(c.kappa.max()))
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

    def result(self, final: Final | None) -> dict:
        p = self.plan
        if final is not None:
            e_pos, e_ori, q = final.e_pos, final.e_ori, final.q
        elif self.last is not None:
            e_pos, e_ori, q = self.last.e_pos[-1], self.last.e_ori[-1], self.last.q[-1]
        else:
            e_pos = e_ori = q = np.full(3, np.nan)
        segments = [
            {
                "target": s["target"],
                "start_s": s["start_s"],
                "reached_s": s["reached_s"],
                "time_to_reach_s": None if s["reached_s"] is None else s["reached_s"] - s["start_s"],
            }
            for s in self.segments
        ]
        return {
            "name": p.scenario.name,
            "robot": p.robot.name,
            "urvel_version": __version__,
            "complete": final is not None,
            "steps": self.steps,
            "steps_planned": p.n_steps,
            "dt_s": p.dt_s,
            "duration_s": self.steps * p.dt_s,
            "final_position_error_m": float(np.linalg.norm(e_pos)),
            "final_orientation_error_rad": float(np.linalg.norm(e_ori)),
            "final_q_rad": [float(v) for v in q],
            "max_joint_speed_rad_s": self.max_speed,
            "saturated_fraction": self.saturated / self.steps if self.steps else 0.0,
            "min_manipulability": self.min_w,
            "min_position_manipulability": self.min_w_position,
            "min_orientation_manipulability": self.min_w_orientation,
            "min_sigma": self.min_sigma,
            "max_condition_number": self.max_kappa,
            "joint_limit_hits": self.limit_hits,
            "pinv_fallbacks": self.fallbacks,
            "targets_reached": sum(s["reached_s"] is not None for s in segments),
            "segments": segments,
            "wall_time_s": self.wall_time_s,
        }

    def close(self, final: Final | None) -> None:
        tmp = temp_path(self.path)
        tmp.write_text(json.dumps(_strict_json(self.result(final)), indent=2, allow_nan=False) + "\n")
        commit(tmp, self.path)

    def abort(self) -> None:
        temp_path(self.path).unlink(missing_ok=True)


def _strict_json(value: object) -> object:
    """inf and NaN are not JSON: write them as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _strict_json(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_strict_json(v) for v in value]
    return value
