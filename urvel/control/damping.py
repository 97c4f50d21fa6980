"""The damping λ of a step, and the 2λ² that enters the law.

The law inverts A = J Jᵀ + 2λ²I (docs/control-law.md, step 4; the factor 2 is the exercise's). λ comes
from one of two strategies, the scenario's ``controller.damping``:

- ``constant``: the scenario's λ, changed only by ``lambda:`` events of the schedule;
- ``adaptive`` (Chiaverini, 1994), from the smallest singular value of J at this step:

      λ_k = λ_max · √(1 − (σ_min/ε)²)   where σ_min < ε,   else 0.

σ_min here is LAPACK's (np.linalg.svd), the value adaptive runs have always used; the monitoring
quantities (control/monitoring.py) compute their σ by one-sided Jacobi instead.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def two_lam_sq(lam: float) -> float:
    """2λ², the term added to J Jᵀ in A = J Jᵀ + 2λ²I (compiled; numpy code calls it too)."""
    return 2.0 * (lam * lam)


def sigma_min(J: np.ndarray) -> np.ndarray:
    """The smallest singular value of J (..., 6, nv), by LAPACK."""
    return np.linalg.svd(J, compute_uv=False)[..., -1]


def adaptive_lam(J: np.ndarray, lam_max: np.ndarray, sigma_threshold: np.ndarray) -> np.ndarray:
    """λ_k of the adaptive strategy for each J (k, 6, nv), with λ_max and ε (k,) of each run."""
    return chiaverini(sigma_min(J), lam_max, sigma_threshold)


def chiaverini(sigma_min: np.ndarray, lam_max: np.ndarray, sigma_threshold: np.ndarray) -> np.ndarray:
    """λ = λ_max·√(1 − (σ_min/ε)²) where σ_min < ε, else 0."""
    ratio = np.minimum(sigma_min / sigma_threshold, 1.0)
    return np.where(sigma_min < sigma_threshold, lam_max * np.sqrt(1.0 - ratio * ratio), 0.0)
