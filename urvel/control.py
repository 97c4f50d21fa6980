"""The control law of SPEC §1, as pure numpy functions: the reference implementation.

Every function takes arrays with any leading batch shape ``(...)``: one sample, or many. Quaternions are
``[w, x, y, z]`` (scalar first, as the exercise writes them). The simulation steps with kernel.py, the
same law compiled, and tests/test_fast_path.py checks the two agree; these functions serve the tests,
the final errors of a run, ``urvel check`` and the recorders.

The arithmetic is written per component in a fixed order (no einsum, cross or small matmuls, whose
kernels pick an order by size), so a result does not depend on the batch it was computed in; atan2 is
libm's (``math.atan2``), as in the kernel: numpy's SIMD arctan2 rounds differently in the last bit.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

THETA_EPS_RAD = 1e-10  # below this angle the orientation error is zero
FALLBACK_RATIO = 1e-12  # eigenvalue ratio of (J Jᵀ + 2λ²I) below which DLS falls back to the SVD pinv
# The cheap tests that rule a fallback out keep this margin from FALLBACK_RATIO, so rounding in them can
# never decide a case that the exact eigenvalue test would decide differently.
SAFE_MARGIN = 10.0

_atan2 = math.atan2


def atan2(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Elementwise libm atan2, as the kernel uses (see the module docstring)."""
    y, x = np.asarray(y, dtype=float), np.asarray(x, dtype=float)
    if y.shape != x.shape:
        y, x = np.broadcast_arrays(y, x)
    out = np.fromiter(map(_atan2, y.ravel().tolist(), x.ravel().tolist()), dtype=float, count=y.size)
    return out.reshape(y.shape)


def orientation_error(quat_desired: np.ndarray, quat_current: np.ndarray) -> np.ndarray:
    """The exercise's quaternion error, the rotation vector of R_d R_cᵀ in base axes [rad].

    quat_*: (..., 4) unit quaternions [w, x, y, z]. Returns (..., 3).
    """
    quat_desired = np.asarray(quat_desired, dtype=float)
    quat_current = np.asarray(quat_current, dtype=float)
    w_d, v_d = quat_desired[..., 0], quat_desired[..., 1:]
    w_c, v_c = quat_current[..., 0], -quat_current[..., 1:]  # q_c⁻¹ = [w_c, −v_c]
    # v_d × v_c, component i = v_d[i+1]·v_c[i+2] − v_d[i+2]·v_c[i+1]: the cyclic shifts are slices of the
    # vectors written twice.
    vd2, vc2 = np.concatenate([v_d, v_d], axis=-1), np.concatenate([v_c, v_c], axis=-1)
    cross = vd2[..., 1:4] * vc2[..., 2:5] - vd2[..., 2:5] * vc2[..., 1:4]
    p = v_d * v_c
    w_e = w_d * w_c - ((p[..., 0] + p[..., 1]) + p[..., 2])
    v_e = (w_d[..., None] * v_c + w_c[..., None] * v_d) + cross
    flip = w_e < 0  # shortest rotation: q and −q are the same orientation
    w_e = np.where(flip, -w_e, w_e)
    v_e = np.where(flip[..., None], -v_e, v_e)
    s = v_e * v_e
    nv = np.sqrt((s[..., 0] + s[..., 1]) + s[..., 2])
    theta = 2.0 * atan2(nv, w_e)
    small = theta < THETA_EPS_RAD
    scale = np.where(small, 0.0, theta / np.where(small, 1.0, nv))
    return scale[..., None] * v_e


def matvec3(K: np.ndarray, v: np.ndarray) -> np.ndarray:
    """K v for (..., 3, 3) and (..., 3), row i as (K_i0 v_0 + K_i1 v_1) + K_i2 v_2."""
    return (K[..., 0] * v[..., 0:1] + K[..., 1] * v[..., 1:2]) + K[..., 2] * v[..., 2:3]


def weighted_error(
    e_pos: np.ndarray, e_ori: np.ndarray, K_position: np.ndarray, K_orientation: np.ndarray
) -> np.ndarray:
    """e = [K_position·e_pos; K_orientation·e_ori], ordered like Pinocchio's [v; ω] Jacobian.

    e_pos, e_ori: (..., 3); K_*: (..., 3, 3). Returns (..., 6).
    """
    e_pos, e_ori = np.asarray(e_pos, dtype=float), np.asarray(e_ori, dtype=float)
    K = np.stack(
        np.broadcast_arrays(np.asarray(K_position, dtype=float), np.asarray(K_orientation, dtype=float)),
        axis=-3,
    )
    e = matvec3(K, np.stack(np.broadcast_arrays(e_pos, e_ori), axis=-2))  # both blocks at once: (..., 2, 3)
    return e.reshape(e.shape[:-2] + (6,))


class DLSResult(NamedTuple):
    u: np.ndarray  # (..., nv) joint command [rad/s]
    fallback: np.ndarray  # (...,) bool: the SVD pseudoinverse was used


_EYE: dict[int, np.ndarray] = {}


def eye(n: int) -> np.ndarray:
    """A cached, read-only identity matrix."""
    I = _EYE.get(n)
    if I is None:
        I = _EYE[n] = np.eye(n)
        I.flags.writeable = False
    return I


def damped_gram(J: np.ndarray, damping: np.ndarray | float) -> np.ndarray:
    """A = J Jᵀ + 2λ² I, with ``damping`` = 2λ² of shape (...,) or a scalar. J: (..., 6, nv)."""
    A = J @ np.swapaxes(J, -1, -2)
    A += np.asarray(damping, dtype=float)[..., None, None] * eye(J.shape[-2])
    return A


def needs_fallback_check(damping: np.ndarray | float, frob2_bound: np.ndarray | float) -> np.ndarray:
    """False where a fallback is impossible: 2λ² alone clears the eigenvalue ratio.

    The eigenvalues of A = J Jᵀ + 2λ²I lie in [2λ², ‖J‖²_F + 2λ²], so with ‖J‖²_F ≤ ``frob2_bound`` the
    ratio is at least 2λ² / (bound + 2λ²).
    """
    damping = np.asarray(damping, dtype=float)
    return damping < SAFE_MARGIN * FALLBACK_RATIO * (frob2_bound + damping)


def fallback_mask(A: np.ndarray, frob2: np.ndarray, damping: np.ndarray) -> np.ndarray:
    """Where the smallest eigenvalue of A = J Jᵀ + 2λ²I is below FALLBACK_RATIO times the largest.

    Two cheap tests rule most cases out first: 2λ² itself, then det(A)/tr(A)ⁿ, a lower bound of the ratio
    (det A = Πλ_i ≤ λ_min λ_maxⁿ⁻¹ and λ_max ≤ tr A). Only the rest need the eigenvalues.
    """
    fallback = np.zeros(A.shape[:-2], dtype=bool)
    maybe = needs_fallback_check(damping, frob2)
    if not np.any(maybe):
        return fallback
    idx = np.flatnonzero(maybe.ravel())
    sub = np.reshape(A, (-1, *A.shape[-2:]))[idx]
    n = A.shape[-1]
    with np.errstate(all="ignore"):
        tr = np.trace(sub, axis1=-2, axis2=-1)
        det = np.linalg.det(sub)
        unsure = ~(det >= SAFE_MARGIN * FALLBACK_RATIO * tr**n)
    if np.any(unsure):
        eig = np.linalg.eigvalsh(sub[unsure])
        fallback.reshape(-1)[idx[unsure]] = eig[..., 0] < FALLBACK_RATIO * eig[..., -1]
    return fallback


def solve_dls(J: np.ndarray, A: np.ndarray, e: np.ndarray) -> np.ndarray:
    """u = Jᵀ A⁻¹ e. J: (..., 6, nv), A: (..., 6, 6), e: (..., 6) → (..., nv)."""
    y = np.linalg.solve(A, e[..., None])[..., 0]  # never singular here: the fallback took those
    return (np.swapaxes(J, -1, -2) @ y[..., None])[..., 0]


def dls(
    J: np.ndarray, e: np.ndarray, lam: np.ndarray | float, frob2_bound: np.ndarray | float | None = None
) -> DLSResult:
    """u = Jᵀ (J Jᵀ + 2λ² I)⁻¹ e, the exercise's damped least squares (note the factor 2).

    Where the smallest eigenvalue of J Jᵀ + 2λ²I is below 1e-12 times the largest, use the minimum-norm
    solution pinv(J)·e instead (singular values below 1e-12·σ_max are zero), so λ = 0 at a singularity
    gives a finite command. J: (..., 6, nv); e: (..., 6); lam: scalar or (...,). ``frob2_bound``, an
    upper bound of ‖J‖²_F (Kinematics.jacobian_frobenius_bound), saves computing it.
    """
    J = np.asarray(J, dtype=float)
    e = np.asarray(e, dtype=float)
    lam = np.asarray(lam, dtype=float)
    damping = 2.0 * (lam * lam)
    A = damped_gram(J, damping)
    batch = np.broadcast_shapes(J.shape[:-2], e.shape[:-1], damping.shape)
    if J.shape[:-2] != batch or e.shape[:-1] != batch:
        J = np.broadcast_to(J, batch + J.shape[-2:])
        A = np.broadcast_to(A, batch + A.shape[-2:])
        e = np.broadcast_to(e, batch + e.shape[-1:])
    damping = np.broadcast_to(damping, batch)
    if frob2_bound is None:
        frob2_bound = np.trace(A, axis1=-2, axis2=-1) - A.shape[-1] * damping  # ‖J‖²_F, for a cheap test
    fallback = fallback_mask(A, np.broadcast_to(frob2_bound, batch), damping)
    if not fallback.any():
        return DLSResult(solve_dls(J, A, e), fallback)
    u = np.empty(batch + J.shape[-1:])
    ok = ~fallback
    u[ok] = solve_dls(J[ok], A[ok], e[ok])
    u[fallback] = (np.linalg.pinv(J[fallback], rcond=FALLBACK_RATIO) @ e[fallback][..., None])[..., 0]
    return DLSResult(u, fallback)


def adaptive_lambda(sigma_min: np.ndarray, lambda_max: np.ndarray, sigma_threshold: np.ndarray) -> np.ndarray:
    """λ = λ_max·√(1 − (σ_min/ε)²) where σ_min < ε, else 0 (Chiaverini 1994)."""
    ratio = np.minimum(sigma_min / sigma_threshold, 1.0)
    return np.where(sigma_min < sigma_threshold, lambda_max * np.sqrt(1.0 - ratio * ratio), 0.0)


class Limited(NamedTuple):
    qd: np.ndarray  # (..., nv) joint velocity after the limit [rad/s]
    saturated: np.ndarray  # (...,) bool: the limit changed u


def limit_clip(u: np.ndarray, v_max: np.ndarray) -> Limited:
    """qd_i = clip(u_i, −v_i, v_i): the exercise's safety node. It bounds each joint, not the direction."""
    qd = np.clip(u, -v_max, v_max)
    return Limited(qd, np.any(qd != u, axis=-1))


def scale_factor(u: np.ndarray, v_max: np.ndarray) -> np.ndarray:
    """s = min(1, min_i v_i/|u_i|), the factor of the `scale` limit. (..., nv) → (...,)."""
    with np.errstate(divide="ignore"):
        return np.minimum(1.0, np.min(v_max / np.abs(u), axis=-1))


def limit_scale(u: np.ndarray, v_max: np.ndarray) -> Limited:
    """qd = s·u with s = min(1, min_i v_i/|u_i|): keeps the direction of u."""
    s = scale_factor(u, v_max)
    return Limited(s[..., None] * u, s < 1.0)


class Manipulability(NamedTuple):
    w: np.ndarray  # (...,) √det(J Jᵀ)
    w_position: np.ndarray  # (...,) √det(J_p J_pᵀ)
    w_orientation: np.ndarray  # (...,) √det(J_o J_oᵀ)
    sigma: np.ndarray  # (..., 6) singular values of J, descending
    kappa: np.ndarray  # (...,) σ_max/σ_min, inf where σ_min = 0


def _dot(a: list[np.ndarray], b: list[np.ndarray]) -> np.ndarray:
    """Σ_i a_i b_i over lists of equal-shape arrays, summed left to right."""
    acc = a[0] * b[0]
    for x, y in zip(a[1:], b[1:], strict=True):
        acc = acc + x * y
    return acc


def row_volume(M: np.ndarray) -> np.ndarray:
    """√det(M Mᵀ) for M (..., 3, n): the volume spanned by the three rows, by modified Gram–Schmidt.

    ‖r_0‖·‖r_1⊥‖·‖r_2⊥‖, the |diagonal| of the QR factor of Mᵀ: as accurate as an SVD (no Gram matrix
    is formed, so a row close to the span of the others gives a tiny volume, not √eps), for a fraction
    of its cost, in elementwise operations only.
    """
    cols = np.moveaxis(np.asarray(M, dtype=float), (-2, -1), (0, 1))  # (3, n, ...)
    rows = [[np.ascontiguousarray(cols[r, c]) for c in range(cols.shape[1])] for r in range(3)]
    volume = None
    basis: list[list[np.ndarray]] = []
    for r in rows:
        for b in basis:  # remove the components along the earlier (unit) directions, one at a time
            d = _dot(r, b)
            r = [x - d * y for x, y in zip(r, b, strict=True)]
        norm = np.sqrt(_dot(r, r))
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = np.where(norm > 0, 1.0 / norm, 0.0)
        basis.append([x * inv for x in r])
        volume = norm if volume is None else volume * norm
    return volume


def manipulability(J: np.ndarray) -> Manipulability:
    """The exercise's gauges: √det(J Jᵀ) is the product of J's singular values; the row-block volumes
    √det(J_p J_pᵀ) and √det(J_o J_oᵀ) come from ``row_volume``."""
    J = np.asarray(J, dtype=float)
    sigma = np.linalg.svd(J, compute_uv=False)
    w = sigma[..., 0].copy()
    for i in range(1, sigma.shape[-1]):
        w *= sigma[..., i]
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = np.where(sigma[..., -1] > 0, sigma[..., 0] / sigma[..., -1], np.inf)
    return Manipulability(w, row_volume(J[..., :3, :]), row_volume(J[..., 3:, :]), sigma, kappa)
