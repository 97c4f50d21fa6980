"""The controller of B runs: one step of the whole law, the one call the loop makes per step.

A step is, in this order: λ_k for the runs with adaptive damping (control/damping.py, from LAPACK's
σ_min of J_k), and the SVD of J_k for the runs of sdls, to_limit or kappa (control/strategies.py); the
compiled law for the batch (control/law.py); then each run that the law left pending: the runs of sdls
and to_limit get their command from the SVD, the others, which it could not rule the fallback out
for, the exact rule and its command (control/fallback.py); both limited and integrated by the law's own
code. A batch of constant runs does only the law.
"""

from __future__ import annotations

import numpy as np

from urvel.control.damping import adaptive_lam
from urvel.control.fallback import resolve
from urvel.control.law import apply_command
from urvel.control.law import step as _law_step
from urvel.control.strategies import ADAPTIVE, Strategies


class Controller:
    """Steps the runs ``runs`` (B,) of params.run_dtype, in place."""

    def __init__(self, runs: np.ndarray):
        self.runs = runs
        # Views of the fields that Python reads or writes every step (a field lookup costs ~0.3 µs).
        self._lam, self._pending, self._e_weighted = runs["lam"], runs["pending"], runs["e_weighted"]
        self._frob2_bound, self._external = runs["frob2_bound"], runs["external"]
        adaptive = np.flatnonzero(runs["strategy"] == ADAPTIVE)
        self._adaptive = adaptive if len(adaptive) else None
        self._lam_max, self._sigma_threshold = runs["lam_max"][adaptive], runs["sigma_threshold"][adaptive]
        strategies = Strategies(runs)
        self._strategies = strategies if strategies else None

    def step(self, J: np.ndarray, X: np.ndarray, record: np.ndarray) -> None:
        """Step k of every run. J (B, 6, nv) and X (B, 7) at q_k; record (B,) of params.record_dtype."""
        self.step_row(J[-1], X[-1], J[None], X[None], record[None], 0)

    def step_row(
        self,
        J_last: np.ndarray,
        X_last: np.ndarray,
        J_steps: np.ndarray,
        X_steps: np.ndarray,
        records: np.ndarray,
        j: int,
    ) -> None:
        """``step`` for row j of a chunk's buffers, as the loop calls it (law.step gives the layout):
        J_steps[j] and X_steps[j] hold every run but the last, whose J_last and X_last are stored here."""
        runs, adaptive, strategies = self.runs, self._adaptive, self._strategies
        if adaptive is not None or strategies is not None:  # they read the whole row first
            J_steps[j, -1], X_steps[j, -1] = J_last, X_last
            J = J_steps[j]
            if adaptive is not None:
                self._lam[adaptive] = adaptive_lam(J[adaptive], self._lam_max, self._sigma_threshold)
            if strategies is not None:
                strategies.before(J)
        if _law_step(J_last, X_last, J_steps, X_steps, runs, records, j):
            J, record = J_steps[j], records[j]
            for b in np.flatnonzero(self._pending):
                if strategies is not None and self._external[b]:
                    strategies.command(J, record, int(b))
                    continue
                u, fell_back = resolve(J[b], self._e_weighted[b], self._lam[b], self._frob2_bound[b])
                apply_command(runs, record, b, u, fell_back)
