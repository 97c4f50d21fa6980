"""The controller of B runs: one step of the whole law, the one call the loop makes per step.

A step is, in this order: λ_k for the runs with adaptive damping (control/damping.py, from LAPACK's
σ_min of J_k); the compiled law for the batch (control/law.py); then, for each run that the law left
pending because it could not rule the fallback out, the exact rule and its command
(control/fallback.py), limited and integrated by the law's own code.
"""

from __future__ import annotations

import numpy as np

from urvel.control.damping import adaptive_lam
from urvel.control.fallback import resolve
from urvel.control.law import apply_command
from urvel.control.law import step as _law_step


class Controller:
    """Steps the runs ``runs`` (B,) of params.run_dtype, in place."""

    def __init__(self, runs: np.ndarray):
        self.runs = runs
        # Views of the fields that Python reads or writes every step (a field lookup costs ~0.3 µs).
        self._lam, self._pending, self._e_weighted = runs["lam"], runs["pending"], runs["e_weighted"]
        self._frob2_bound = runs["frob2_bound"]
        adaptive = np.flatnonzero(runs["adaptive"])
        self._adaptive = adaptive if len(adaptive) else None
        self._lam_max, self._sigma_threshold = runs["lam_max"][adaptive], runs["sigma_threshold"][adaptive]

    def step(self, J: np.ndarray, X: np.ndarray, record: np.ndarray) -> None:
        """Step k of every run. J (B, 6, nv) and X (B, 7) at q_k; record (B,) of params.record_dtype."""
        runs, adaptive = self.runs, self._adaptive
        if adaptive is not None:
            self._lam[adaptive] = adaptive_lam(J[adaptive], self._lam_max, self._sigma_threshold)
        if _law_step(J, X, runs, record):
            for b in np.flatnonzero(self._pending):
                u, fell_back = resolve(J[b], self._e_weighted[b], self._lam[b], self._frob2_bound[b])
                apply_command(runs, record, b, u, fell_back)
