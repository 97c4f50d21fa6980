"""series.npz: a run's time series for figures, decimated to at most ``MAX_POINTS`` points.

summary.json holds a run's extrema; the sweep report also needs the curves (errors, joint speed,
manipulability, σ_min, λ against time). This recorder keeps them at a fixed stride of ``bucket_steps``
samples, reduced so that no spike is lost between points (``COLUMNS`` names each array, its per-sample
value and its reduction):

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
| ``q_rad`` | (P, nv) | each joint's position at the bucket's first sample [rad] |
| ``qd_rad_s`` | (P, nv) | per joint, the signed value of the sample with the largest abs(qd_i) (after the limit): a spike of either sign is kept [rad/s] |
| ``e_pos_m``, ``e_ori_rad`` | (P, 3) | the error vectors t_d − t [m] and the rotation vector [rad], unweighted, at the bucket's first sample |
| ``u_norm_rad_s`` | (P,) | max of ‖u‖₂, the command before the limit [rad/s] |
| ``dls_bound_rad_s`` | (P,) | max of the DLS bound ‖v‖/(2√2 λ_k), v = [K_p e_pos; K_o e_ori] with the gains active at that sample (inf where λ_k = 0) |
| ``dls_bound_ratio`` | (P,) | max of ‖u‖₂ / that bound (0 where it does not apply: reset, λ_k = 0, v = 0); at most 1 for the DLS law |

Scalars and labels: ``bucket_steps``, ``dt_s``, ``v_max_rad_s`` (nv,), ``goal_names`` (G,) str,
``tolerance_m``, ``tolerance_rad``. The file is an ordinary ``np.load``-able archive, written under a
temp name and renamed when complete, uncompressed; the same run gives the same bytes. The arrays from ``q_rad`` on
are newer than the others, which they leave as they were, bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Literal, NamedTuple

import numpy as np

from urvel.atomic import commit, discard, temp_path
from urvel.plan import Plan
from urvel.recorders.series_gains import dls_bound_rad_s
from urvel.streams import Chunk, Final

MAX_POINTS = 2000
Reduce = Literal["max", "min", "mean", "first", "absmax"]


class Column(NamedTuple):
    """One per-sample value (or a row of ``width`` values), and how a bucket of samples reduces it."""

    name: str  # the array in series.npz
    reduce: Reduce  # absmax: the signed value of largest magnitude (kept as a max and a min slot)
    of: Callable[[Chunk], np.ndarray] | None  # [n] or [n, width] per sample (float64: every value is exact)
    to_file: Callable[[np.ndarray], np.ndarray] | None = None  # the stored array, from the reduced one
    width: Callable[[Plan], int] | None = None  # None: one value per sample
    stored: bool = True  # False: an input of a derived column only


# In the file's order; the scalars and labels follow. A column whose ``of`` is None is derived
# from the others' per-sample values when its rows are reduced (``_derive``): it needs the gains of the
# plan as it is then, which a live session only knows at its end.
COLUMNS: tuple[Column, ...] = (
    Column("position_error_m", "max", lambda c: c.position_error_m),
    Column("orientation_error_rad", "max", lambda c: c.orientation_error_rad),
    Column("max_abs_qd_rad_s", "max", lambda c: _max_abs(c.qd)),
    Column("max_abs_u_rad_s", "max", lambda c: _max_abs(c.u)),
    Column("lam", "max", lambda c: c.lam),
    Column("reset", "max", lambda c: c.reset, lambda v: v > 0),
    Column("w", "min", lambda c: c.w),
    Column("w_position", "min", lambda c: c.w_position),
    Column("w_orientation", "min", lambda c: c.w_orientation),
    Column("sigma_min", "min", lambda c: c.sigma[:, -1]),
    Column("saturated_fraction", "mean", lambda c: c.saturated),
    Column("goal", "first", lambda c: c.goal, lambda v: v.astype(np.int32)),
    Column("t_s", "first", lambda c: c.t_ns, lambda v: v.astype(np.int64) / 1e9),  # exact in ns until the end
    Column("q_rad", "first", lambda c: c.q, width=lambda p: p.nv),
    Column("qd_rad_s", "absmax", lambda c: c.qd, width=lambda p: p.nv),
    Column("e_pos_m", "first", lambda c: c.e_pos, width=lambda p: 3),
    Column("e_ori_rad", "first", lambda c: c.e_ori, width=lambda p: 3),
    Column("u_norm_rad_s", "max", lambda c: np.sqrt(np.einsum("ij,ij->i", c.u, c.u))),
    Column("dls_bound_rad_s", "max", None),
    Column("dls_bound_ratio", "max", None),
    Column("step", "first", lambda c: c.step, stored=False),
)
_UFUNC = {"max": np.maximum, "min": np.minimum, "mean": np.add, "first": None}  # None: the first sample


class _Layout:
    """Where each column's per-sample values sit in a row, and which slots each reduction folds.

    An absmax column has two slots in the reduced table (its max, then its min), one in a sample row.
    Tables are column-major, (slots, samples): each slot's samples lie contiguous, which the reductions
    and the derived columns read fastest.
    """

    def __init__(self, plan: Plan):
        self.raw: dict[str, slice] = {}  # column -> its slots in a per-sample row
        self.out: dict[str, slice] = {}  # column -> its slots in a reduced row
        self.folds: dict[str, tuple[list[int], list[int]]] = {k: ([], []) for k in _UFUNC}  # (raw, out)
        i = j = 0
        for col in COLUMNS:
            w, start = (1 if col.width is None else col.width(plan)), j
            for kind in ("max", "min") if col.reduce == "absmax" else (col.reduce,):
                self.folds[kind][0].extend(range(i, i + w))
                self.folds[kind][1].extend(range(j, j + w))
                j += w
            self.raw[col.name], self.out[col.name] = slice(i, i + w), slice(start, j)
            i += w
        self.width, self.reduced_width = i, j


def bucket_steps_for(n_steps: int, max_points: int = MAX_POINTS) -> int:
    """The decimation stride: the smallest whole number of samples per point that fits ``max_points``."""
    return max(1, math.ceil(n_steps / max_points))


class SeriesRecorder:
    """Reduces each chunk to buckets of ``bucket_steps`` samples; a bucket cut by a chunk edge carries over.

    ``open_ended``: the run's length is not known until it ends (a live session), so neither is the
    stride. The per-sample rows then go to a spool file beside the output, and are reduced at ``close``
    with the plan the recorder holds by then, so the file is the one a batch run of that plan writes.
    """

    def __init__(self, plan: Plan, path: Path, max_points: int = MAX_POINTS, open_ended: bool = False):
        self.plan, self.path, self.max_points = plan, path, max_points
        self.layout = _Layout(plan)
        self.bucket = bucket_steps_for(plan.n_steps, max_points)
        self.pending = np.empty((self.layout.width, 0))  # per-sample slots of the unfinished bucket
        self.done: list[np.ndarray] = []  # reduced slots, a column per bucket
        self.count: list[np.ndarray] = []  # samples per bucket
        self.spool = path.with_name(f".{path.name}.rows") if open_ended else None
        if self.spool is not None:
            self.spool.write_bytes(b"")

    def write(self, c: Chunk) -> None:
        r = np.zeros((self.layout.width, len(c)))
        for col in COLUMNS:
            if col.of is not None:
                r[self.layout.raw[col.name]] = col.of(c).reshape(len(c), -1).T
        if self.spool is None:
            self._add(r)
        else:
            with self.spool.open("ab") as f:
                f.write(np.ascontiguousarray(r.T).tobytes())  # sample after sample, to read back in blocks

    def _derive(self, r: np.ndarray) -> None:
        """Fill the DLS slots of per-sample slots ``r`` in place, with the plan's gains at each step."""
        at = self.layout.raw
        col = {k: r[at[k]] for k in ("e_pos_m", "e_ori_rad", "lam", "reset", "u_norm_rad_s", "step")}
        bound = dls_bound_rad_s(self.plan, col["step"][0], col["e_pos_m"], col["e_ori_rad"], col["lam"][0])
        u = col["u_norm_rad_s"][0]
        applies = np.isfinite(bound) & (bound > 0) & (col["reset"][0] == 0)
        r[at["dls_bound_rad_s"].start] = bound
        r[at["dls_bound_ratio"].start] = np.divide(u, bound, out=np.zeros_like(u), where=applies)

    def _add(self, r: np.ndarray) -> None:
        self._derive(r)
        rows = np.concatenate([self.pending, r], axis=1) if self.pending.shape[1] else r
        whole = rows.shape[1] - rows.shape[1] % self.bucket
        self._reduce(rows[:, :whole])
        self.pending = rows[:, whole:]

    def _reduce(self, rows: np.ndarray) -> None:
        n = rows.shape[1]
        if n == 0:
            return
        starts = np.arange(0, n, self.bucket)
        out = np.empty((self.layout.reduced_width, len(starts)))
        for kind, (src, dst) in self.layout.folds.items():
            ufunc = _UFUNC[kind]
            out[dst] = rows[src][:, starts] if ufunc is None else ufunc.reduceat(rows[src], starts, axis=1)
        self.done.append(out)
        self.count.append(np.diff(np.append(starts, n)))

    def _unspool(self) -> None:
        """Reduce the spooled rows with the stride of the plan as it is now (open-ended runs)."""
        assert self.spool is not None
        self.bucket = bucket_steps_for(self.plan.n_steps, self.max_points)
        width, block = 8 * self.layout.width, 1 << 16
        with self.spool.open("rb") as f:
            while data := f.read(width * block):
                self._add(np.frombuffer(data, dtype=np.float64).reshape(-1, self.layout.width).T.copy())
        self.spool.unlink()
        self.spool = None

    def arrays(self) -> dict[str, np.ndarray | np.generic]:
        """Everything the file holds (also for tests): the columns, then the run's scalars and names."""
        if self.spool is not None:
            self._unspool()
        if self.pending.shape[1]:
            self._reduce(self.pending)
            self.pending = self.pending[:, :0]
        p = self.plan
        table = np.concatenate(self.done, axis=1) if self.done else np.empty((self.layout.reduced_width, 0))
        count = np.concatenate(self.count) if self.count else np.empty(0)
        cat: dict[str, np.ndarray | np.generic] = {}
        for col in COLUMNS:
            v = table[self.layout.out[col.name]].T.copy()
            if col.reduce == "absmax":  # the max slots, then the min slots: keep the larger magnitude
                hi, lo = np.split(v, 2, axis=1)
                v = np.where(hi >= -lo, hi, lo)
            if col.reduce == "mean":
                v = v / np.maximum(count, 1)[:, None]
            if col.width is None:
                v = v[:, 0]
            if col.stored:
                cat[col.name] = v if col.to_file is None else col.to_file(v)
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
            # Stored, not deflated: these curves shrink by 17 % only, and deflating took 40 ms a run.
            # numpy's stub lets **kwds fill allow_pickle: bool, so a dict of arrays "cannot" be passed
            np.savez(f, **self.arrays())  # type: ignore[arg-type]
        commit(tmp, self.path)

    def abort(self) -> None:
        discard(temp_path(self.path))
        if self.spool is not None:
            discard(self.spool)


def _max_abs(a: np.ndarray) -> np.ndarray:
    """max_i |a[:, i]|, one column at a time (6× faster than a reduction along a short last axis)."""
    out = np.abs(a[:, 0])
    for j in range(1, a.shape[1]):
        np.maximum(out, np.abs(a[:, j]), out=out)
    return out


def load_series(path: Path) -> dict[str, np.ndarray]:
    """Read a series.npz back as a dict of arrays (scalars as 0-d arrays)."""
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}
