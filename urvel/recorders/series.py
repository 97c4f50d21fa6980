"""series.npz: a run's time series for figures, decimated to at most ``MAX_POINTS`` points.

summary.json holds a run's extrema; the sweep report also needs the curves (errors, joint speed,
manipulability, σ_min, λ against time). This recorder keeps them at a fixed stride of ``bucket_steps``
samples, reduced so that no spike is lost between points:

| array | shape | per bucket of ``bucket_steps`` samples |
|---|---|---|
| ``t_s`` | (P,) | the time of the bucket's first sample [s] |
| ``position_error_m``, ``orientation_error_rad`` | (P,) | max of ‖e_pos‖ [m], θ = ‖e_ori‖ [rad] |
| ``max_abs_qd_rad_s`` | (P,) | max over the bucket of max_i abs(qd_i), after the limit [rad/s] |
| ``max_abs_u_rad_s`` | (P,) | the same for the command u, before the limit [rad/s] |
| ``w``, ``w_position``, ``w_orientation`` | (P,) | min of each manipulability index |
| ``sigma_min`` | (P,) | min of σ_6, the smallest singular value of J |
| ``lam`` | (P,) | max of the damping λ_k |
| ``saturated_fraction`` | (P,) | fraction of samples where the velocity limit changed u |
| ``reset`` | (P,) bool | reset mode was on in any sample |
| ``goal`` | (P,) int32 | the active goal at the bucket's first sample (index into ``goal_names``) |

Scalars and labels: ``bucket_steps``, ``dt_s``, ``v_max_rad_s`` (nv,), ``goal_names`` (G,) str,
``tolerance_m``, ``tolerance_rad``. The file is an ordinary ``np.load``-able archive, written under a
temp name and renamed when complete; the same run gives the same bytes.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from urvel.plan import Plan
from urvel.recorders.base import commit, temp_path
from urvel.streams import Chunk, Final

MAX_POINTS = 2000

# Columns of the per-sample table, by how a bucket reduces them.
_MAX = ("position_error_m", "orientation_error_rad", "max_abs_qd_rad_s", "max_abs_u_rad_s", "lam", "reset")
_MIN = ("w", "w_position", "w_orientation", "sigma_min")
_SUM = ("saturated_fraction",)  # a count here, divided by the bucket's length at the end
_FIRST = ("t_ns", "goal")
_COLUMNS = (*_MAX, *_MIN, *_SUM, *_FIRST)
_NMAX, _NMIN = len(_MAX), len(_MIN)


def bucket_steps_for(n_steps: int, max_points: int = MAX_POINTS) -> int:
    """The decimation stride: the smallest whole number of samples per point that fits ``max_points``."""
    return max(1, math.ceil(n_steps / max_points))


class SeriesRecorder:
    """Reduces each chunk to buckets of ``bucket_steps`` samples; a bucket cut by a chunk edge carries over."""

    def __init__(self, plan: Plan, path: Path, max_points: int = MAX_POINTS):
        self.plan, self.path = plan, path
        self.bucket = bucket_steps_for(plan.n_steps, max_points)
        self.pending = np.empty((0, len(_COLUMNS)))  # per-sample rows of the unfinished bucket
        self.done: list[np.ndarray] = []  # reduced rows, one per bucket
        self.count: list[np.ndarray] = []  # samples per bucket

    def write(self, c: Chunk) -> None:
        n = len(c)
        rows = np.empty((len(self.pending) + n, len(_COLUMNS)))  # every value is exact in float64
        rows[: len(self.pending)] = self.pending
        r = rows[len(self.pending) :]
        r[:, 0] = c.position_error_m
        r[:, 1] = c.orientation_error_rad
        _max_abs(c.qd, r[:, 2])
        _max_abs(c.u, r[:, 3])
        r[:, 4], r[:, 5] = c.lam, c.reset
        r[:, 6], r[:, 7], r[:, 8], r[:, 9] = c.w, c.w_position, c.w_orientation, c.sigma[:, -1]
        r[:, 10], r[:, 11], r[:, 12] = c.saturated, c.t_ns, c.goal
        whole = len(rows) - len(rows) % self.bucket
        self._reduce(rows[:whole])
        self.pending = rows[whole:]

    def _reduce(self, rows: np.ndarray) -> None:
        n = len(rows)
        if n == 0:
            return
        starts = np.arange(0, n, self.bucket)
        out = np.empty((len(starts), len(_COLUMNS)))
        i, j, k = _NMAX, _NMAX + _NMIN, _NMAX + _NMIN + 1
        out[:, :i] = np.maximum.reduceat(rows[:, :i], starts, axis=0)
        out[:, i:j] = np.minimum.reduceat(rows[:, i:j], starts, axis=0)
        out[:, j:k] = np.add.reduceat(rows[:, j:k], starts, axis=0)
        out[:, k:] = rows[starts, k:]
        self.done.append(out)
        self.count.append(np.diff(np.append(starts, n)))

    def arrays(self) -> dict[str, np.ndarray]:
        """Everything the file holds (also for tests)."""
        if len(self.pending):
            self._reduce(self.pending)
            self.pending = self.pending[:0]
        p = self.plan
        table = np.concatenate(self.done) if self.done else np.empty((0, len(_COLUMNS)))
        count = np.concatenate(self.count) if self.count else np.empty(0)
        cat = {name: table[:, i].copy() for i, name in enumerate(_COLUMNS)}
        cat["saturated_fraction"] = cat["saturated_fraction"] / np.maximum(count, 1)
        cat["reset"] = cat["reset"] > 0
        cat["t_s"] = cat.pop("t_ns").astype(np.int64) / 1e9
        cat["goal"] = cat["goal"].astype(np.int32)
        cat.update(
            bucket_steps=np.int64(self.bucket),
            dt_s=np.float64(p.dt_s),
            v_max_rad_s=np.asarray(p.v_max_rad_s, dtype=float),
            goal_names=np.array(p.goal_names, dtype=str),
            tolerance_m=np.float64(p.tolerance_m),
            tolerance_rad=np.float64(p.tolerance_rad),
        )
        return cat

    def close(self, final: Final | None) -> None:
        tmp = temp_path(self.path)
        with tmp.open("wb") as f:  # a file object: np.savez would otherwise append ".npz" to the temp name
            np.savez_compressed(f, **self.arrays())
        commit(tmp, self.path)

    def abort(self) -> None:
        temp_path(self.path).unlink(missing_ok=True)


def _max_abs(a: np.ndarray, out: np.ndarray) -> None:
    """out = max_i |a[:, i]|, one column at a time (6× faster than a reduction along a short last axis)."""
    np.abs(a[:, 0], out=out)
    for j in range(1, a.shape[1]):
        np.maximum(out, np.abs(a[:, j]), out=out)


def load_series(path: Path) -> dict[str, np.ndarray]:
    """Read a series.npz back as a dict of arrays (scalars as 0-d arrays)."""
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}
