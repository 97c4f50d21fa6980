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

# name -> (reduction, dtype) over one bucket
_REDUCE = {
    "position_error_m": (np.maximum, float),
    "orientation_error_rad": (np.maximum, float),
    "max_abs_qd_rad_s": (np.maximum, float),
    "max_abs_u_rad_s": (np.maximum, float),
    "w": (np.minimum, float),
    "w_position": (np.minimum, float),
    "w_orientation": (np.minimum, float),
    "sigma_min": (np.minimum, float),
    "lam": (np.maximum, float),
    "saturated_fraction": (np.add, float),  # a sum here, divided by the bucket's length at the end
    "reset": (np.logical_or, bool),
}


def bucket_steps_for(n_steps: int, max_points: int = MAX_POINTS) -> int:
    """The decimation stride: the smallest whole number of samples per point that fits ``max_points``."""
    return max(1, math.ceil(n_steps / max_points))


class SeriesRecorder:
    """Reduces each chunk to buckets of ``bucket_steps`` samples; a bucket cut by a chunk edge carries over."""

    def __init__(self, plan: Plan, path: Path, max_points: int = MAX_POINTS):
        self.plan, self.path = plan, path
        self.bucket = bucket_steps_for(plan.n_steps, max_points)
        self.pending: dict[str, np.ndarray] = {}  # per-sample values of the unfinished bucket
        self.done: dict[str, list[np.ndarray]] = {k: [] for k in (*_REDUCE, "t_ns", "goal", "count")}

    def write(self, c: Chunk) -> None:
        per_sample = {
            "position_error_m": c.position_error_m,
            "orientation_error_rad": c.orientation_error_rad,
            "max_abs_qd_rad_s": np.abs(c.qd).max(axis=-1),
            "max_abs_u_rad_s": np.abs(c.u).max(axis=-1),
            "w": c.w,
            "w_position": c.w_position,
            "w_orientation": c.w_orientation,
            "sigma_min": c.sigma[:, -1],
            "lam": c.lam,
            "saturated_fraction": c.saturated.astype(float),
            "reset": c.reset,
            "t_ns": c.t_ns,
            "goal": c.goal,
        }
        if self.pending:
            per_sample = {k: np.concatenate([self.pending[k], v]) for k, v in per_sample.items()}
        n = len(per_sample["t_ns"])
        whole = n - n % self.bucket
        self._reduce({k: v[:whole] for k, v in per_sample.items()})
        self.pending = {k: v[whole:] for k, v in per_sample.items()} if whole < n else {}

    def _reduce(self, values: dict[str, np.ndarray]) -> None:
        n = len(values["t_ns"])
        if n == 0:
            return
        starts = np.arange(0, n, self.bucket)
        for k, (ufunc, _) in _REDUCE.items():
            self.done[k].append(ufunc.reduceat(values[k], starts))
        self.done["t_ns"].append(values["t_ns"][starts])
        self.done["goal"].append(values["goal"][starts])
        self.done["count"].append(np.diff(np.append(starts, n)))

    def arrays(self) -> dict[str, np.ndarray]:
        """Everything the file holds (also for tests)."""
        if self.pending:
            self._reduce(self.pending)
            self.pending = {}
        p = self.plan
        cat = {
            k: np.concatenate(v) if v else np.empty(0, dtype=_REDUCE.get(k, (None, np.int64))[1])
            for k, v in self.done.items()
        }
        count = cat.pop("count")
        cat["saturated_fraction"] = cat["saturated_fraction"] / np.maximum(count, 1)
        cat["t_s"] = cat.pop("t_ns") / 1e9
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


def load_series(path: Path) -> dict[str, np.ndarray]:
    """Read a series.npz back as a dict of arrays (scalars as 0-d arrays)."""
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}
