"""When damped least squares falls back to the SVD pseudoinverse, and the command it then gives.

The rule (docs/control-law.md, step 5): with A = J Jᵀ + 2λ²I (6 × 6, symmetric positive semi-definite),
the step falls back when

    λ_min(A) < FALLBACK_RATIO · λ_max(A),        FALLBACK_RATIO = 1e-12,

and then commands the minimum-norm u = pinv(J)·e, singular values below 1e-12·σ_max counted as zero.
Otherwise u = Jᵀ A⁻¹ e. No command is NaN or infinite, λ = 0 at an exact singularity included.

Deciding it exactly takes the eigenvalues of A, about 20 µs in numpy; nearly every step is far from the
threshold, so three cheap tests that can only ever *rule the fallback out* come first, each with a
margin SAFE_MARGIN = 10 so that rounding in a cheap test never decides a case the exact one would
decide the other way:

1. ``needs_check``, from λ alone: the eigenvalues of A lie in [2λ², ‖J‖²_F + 2λ²], and ‖J‖²_F is
   bounded over all configurations (Kinematics.jacobian_frobenius_bound), so the ratio is at least
   2λ²/(bound + 2λ²). Where that clears the threshold (any λ above about 1e-5), nothing else is tested.
2. ``ruled_out``, inside the compiled law, from the Cholesky factor A = L Lᵀ it solves with:
   ‖A⁻¹‖₂ ≤ ‖L⁻¹‖²_F and λ_max ≤ tr A, so λ_min/λ_max ≥ 1/(‖L⁻¹‖²_F · tr A), within a factor n² of
   the truth. A step that neither test clears (or whose Cholesky factorization fails) is *pending*.
3. ``resolve``, for a pending run, in numpy: det A / (tr A)ⁿ bounds the ratio from below
   (det A = Πλ_i ≤ λ_min λ_maxⁿ⁻¹), and only what that leaves gets the exact eigenvalue test.

A pending run that does not fall back is solved by LU (np.linalg.solve), one that does by the SVD.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from urvel.control.damping import two_lam_sq

FALLBACK_RATIO = 1e-12  # eigenvalue ratio of A below which the step falls back to pinv(J)
SAFE_MARGIN = 10.0  # how far every cheap test keeps from FALLBACK_RATIO
_RATIO_BOUND = SAFE_MARGIN * FALLBACK_RATIO

_EYE = np.eye(6)
_EYE.flags.writeable = False


@njit(cache=True)
def needs_check(two_lam_sq_k: float, frob2_bound: float) -> bool:
    """Test 1: False where 2λ² of the step alone rules the fallback out; ``frob2_bound`` ≥ ‖J‖²_F."""
    return two_lam_sq_k < SAFE_MARGIN * FALLBACK_RATIO * (frob2_bound + two_lam_sq_k)


@njit(cache=True)
def ruled_out(L, trace, z) -> bool:
    """Test 2: True where the Cholesky factor L (lower triangle of the 6 × 6 ``L``) of A proves
    λ_min/λ_max ≥ SAFE_MARGIN·FALLBACK_RATIO, from ‖L⁻¹‖²_F and ``trace`` = tr A. z: scratch (6,)."""
    n = L.shape[0]
    inv_frob2 = 0.0  # ‖L⁻¹‖²_F, column by column: L z = e_j
    for j in range(n):
        for i in range(j):
            z[i] = 0.0
        z[j] = 1.0 / L[j, j]
        inv_frob2 += z[j] * z[j]
        for i in range(j + 1, n):
            s = 0.0
            for k in range(j, i):
                s -= L[i, k] * z[k]
            z[i] = s / L[i, i]
            inv_frob2 += z[i] * z[i]
    return inv_frob2 * trace * _RATIO_BOUND <= 1.0


def resolve(J: np.ndarray, e: np.ndarray, lam: float, frob2_bound: float) -> tuple[np.ndarray, bool]:
    """The command u (nv,) [rad/s] of a pending run, and whether it fell back (test 3, then the rule).

    J (6, nv) at q_k; e (6,) the weighted error; λ of the step; ``frob2_bound`` ≥ ‖J‖²_F. Worked as a
    batch of one, so that numpy takes the same LAPACK paths, and gives the same bits, as it always has.
    """
    J, e = J[None], np.array(e)[None]
    two_lam_sq_k = two_lam_sq(lam)
    A = J @ np.swapaxes(J, -1, -2)
    A += np.asarray(two_lam_sq_k, dtype=float)[..., None, None] * _EYE
    if needs_check(two_lam_sq_k, frob2_bound) and _falls_back(A):
        u = (np.linalg.pinv(J, rcond=FALLBACK_RATIO) @ e[..., None])[..., 0]
        return u[0], True
    y = np.linalg.solve(A, e[..., None])[..., 0]  # never singular here: the rule took those
    return (np.swapaxes(J, -1, -2) @ y[..., None])[0, :, 0], False


def _falls_back(A: np.ndarray) -> bool:
    """The rule for A (1, 6, 6): test 3 first, then the eigenvalues."""
    n = A.shape[-1]
    with np.errstate(all="ignore"):
        tr = np.trace(A, axis1=-2, axis2=-1)
        det = np.linalg.det(A)
        unsure = ~(det >= SAFE_MARGIN * FALLBACK_RATIO * tr**n)
    if not unsure[0]:
        return False
    eig = np.linalg.eigvalsh(A)
    return bool(eig[0, 0] < FALLBACK_RATIO * eig[0, -1])
