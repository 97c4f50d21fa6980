"""The control law of docs/control-law.md in plain numpy: the reference the tests hold urvel.control to.

One function per step of the page, each over any leading batch shape (...). The arithmetic is written
per component, in the order the page reads and the compiled law evaluates: no einsum or small matmul
(numpy picks their summation order by size) and libm's atan2 (numpy's SIMD arctan2 rounds differently
in the last bit), so that the two agree bit for bit. (J Jᵀ + 2λ²I) y = e is solved by Cholesky, written
out in the same order; ``test_reference_solve_is_the_formula`` ties it to np.linalg.solve.

Quaternions are [w, x, y, z]; units are the page's: m, rad, s.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

THETA_EPS_RAD = 1e-10  # below this angle the orientation error is zero
FALLBACK_RATIO = 1e-12  # λ_min(A) < FALLBACK_RATIO·λ_max(A): DLS falls back to pinv(J)


def atan2(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Elementwise libm atan2."""
    y, x = np.broadcast_arrays(np.asarray(y, dtype=float), np.asarray(x, dtype=float))
    out = np.fromiter(map(math.atan2, y.ravel().tolist(), x.ravel().tolist()), dtype=float, count=y.size)
    return out.reshape(y.shape)


def orientation_error(quat_desired: np.ndarray, quat_current: np.ndarray) -> np.ndarray:
    """Step 2: the rotation vector of R_d R_cᵀ [rad] from unit quaternions (..., 4). Returns (..., 3)."""
    q_d, q_c = np.asarray(quat_desired, dtype=float), np.asarray(quat_current, dtype=float)
    w_d, x_d, y_d, z_d = (q_d[..., i] for i in range(4))
    w_c, x_c, y_c, z_c = q_c[..., 0], -q_c[..., 1], -q_c[..., 2], -q_c[..., 3]  # q_c⁻¹ = [w_c, −v_c]
    w_e = w_d * w_c - ((x_d * x_c + y_d * y_c) + z_d * z_c)  # q_d ⊗ q_c⁻¹
    v = np.stack(
        [
            (w_d * x_c + w_c * x_d) + (y_d * z_c - z_d * y_c),
            (w_d * y_c + w_c * y_d) + (z_d * x_c - x_d * z_c),
            (w_d * z_c + w_c * z_d) + (x_d * y_c - y_d * x_c),
        ],
        axis=-1,
    )
    flip = w_e < 0.0  # the shorter way round
    w_e, v = np.where(flip, -w_e, w_e), np.where(flip[..., None], -v, v)
    norm_v = np.sqrt((v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1]) + v[..., 2] * v[..., 2])
    theta = 2.0 * atan2(norm_v, w_e)
    small = theta < THETA_EPS_RAD
    scale = np.where(small, 0.0, theta / np.where(small, 1.0, norm_v))
    return scale[..., None] * v


def matvec3(K: np.ndarray, v: np.ndarray) -> np.ndarray:
    """K v for (..., 3, 3) and (..., 3), row i as (K_i0 v_0 + K_i1 v_1) + K_i2 v_2."""
    return np.stack(
        [(K[..., i, 0] * v[..., 0] + K[..., i, 1] * v[..., 1]) + K[..., i, 2] * v[..., 2] for i in range(3)],
        -1,
    )


def weighted_error(e_pos, e_ori, K_position, K_orientation) -> np.ndarray:
    """Step 3: e = [K_position·e_pos; K_orientation·e_ori], (..., 6)."""
    return np.concatenate([matvec3(K_position, e_pos), matvec3(K_orientation, e_ori)], axis=-1)


def damped_gram(J: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """A = J Jᵀ + 2λ²I for J (..., 6, nv) and λ (...); each entry summed over the joints in order."""
    batch, nv = J.shape[:-2], J.shape[-1]
    A = np.zeros(batch + (6, 6))
    for i in range(6):
        for j in range(6):
            s = np.zeros(batch)
            for k in range(nv):
                s = s + J[..., i, k] * J[..., j, k]
            A[..., i, j] = s
        A[..., i, i] += 2.0 * (lam * lam)
    return A


def falls_back(A: np.ndarray) -> np.ndarray:
    """Step 5, the rule: λ_min(A) < FALLBACK_RATIO·λ_max(A), from the eigenvalues. (..., 6, 6) → (...)."""
    eig = np.linalg.eigvalsh(A)
    return eig[..., 0] < FALLBACK_RATIO * eig[..., -1]


def cholesky_solve(A: np.ndarray, e: np.ndarray) -> np.ndarray:
    """y with A y = e, A = L Lᵀ symmetric positive definite (..., 6, 6); e (..., 6)."""
    n = A.shape[-1]
    L = np.zeros_like(A)
    for i in range(n):
        for j in range(i + 1):
            s = A[..., i, j]
            for k in range(j):
                s = s - L[..., i, k] * L[..., j, k]
            L[..., i, j] = np.sqrt(s) if i == j else s / L[..., j, j]
    y = np.zeros_like(e)
    for i in range(n):  # L z = e
        s = e[..., i]
        for k in range(i):
            s = s - L[..., i, k] * y[..., k]
        y[..., i] = s / L[..., i, i]
    for i in range(n - 1, -1, -1):  # Lᵀ y = z
        s = y[..., i]
        for k in range(i + 1, n):
            s = s - L[..., k, i] * y[..., k]
        y[..., i] = s / L[..., i, i]
    return y


class DLS(NamedTuple):
    u: np.ndarray  # (..., nv) [rad/s]
    fallback: np.ndarray  # (...) bool: u = pinv(J)·e


def dls(J: np.ndarray, e: np.ndarray, lam: np.ndarray | float) -> DLS:
    """Steps 4 to 6: u = Jᵀ(J Jᵀ + 2λ²I)⁻¹ e, or pinv(J)·e where the rule says so."""
    J, e = np.asarray(J, dtype=float), np.asarray(e, dtype=float)
    batch = np.broadcast_shapes(J.shape[:-2], e.shape[:-1], np.shape(lam))
    J, e = np.broadcast_to(J, batch + J.shape[-2:]), np.broadcast_to(e, batch + (6,))
    lam = np.broadcast_to(np.asarray(lam, dtype=float), batch)
    A = damped_gram(J, lam)
    fallback = falls_back(A)
    with np.errstate(all="ignore"):  # the fallback's A may have no Cholesky factor: those are replaced
        y = cholesky_solve(A, e)
    u = np.stack([sum_in_order(J[..., :, i] * y) for i in range(J.shape[-1])], axis=-1)  # Jᵀ y
    if fallback.any():
        u[fallback] = (np.linalg.pinv(J[fallback], rcond=FALLBACK_RATIO) @ e[fallback][..., None])[..., 0]
    return DLS(u, fallback)


def sum_in_order(x: np.ndarray) -> np.ndarray:
    """Σ over the last axis, left to right, from 0."""
    s = np.zeros(x.shape[:-1])
    for k in range(x.shape[-1]):
        s = s + x[..., k]
    return s


class Limited(NamedTuple):
    qd: np.ndarray  # (..., nv) [rad/s]
    saturated: np.ndarray  # (...) bool: the limit changed u


def limit_clip(u: np.ndarray, v_max: np.ndarray) -> Limited:
    """Step 7, `clip`: qd_i = clip(u_i, −v_i, v_i), per joint."""
    qd = np.minimum(np.maximum(u, -v_max), v_max)
    return Limited(qd, np.any(qd != u, axis=-1))


def limit_scale(u: np.ndarray, v_max: np.ndarray) -> Limited:
    """Step 7, `scale`: qd = s·u, s = min(1, min_i v_i/|u_i|), which keeps the direction of u."""
    with np.errstate(divide="ignore"):
        s = np.minimum(1.0, np.min(v_max / np.abs(u), axis=-1))
    return Limited(s[..., None] * u, s < 1.0)


def integrate(q, qd, dt_s, q_lower, q_upper) -> tuple[np.ndarray, np.ndarray]:
    """Step 8: q ← clamp(q + dt·qd); and how many joints the clamp stopped, (...) int."""
    moved = q + dt_s * qd
    q_next = np.minimum(np.maximum(moved, q_lower), q_upper)
    return q_next, np.count_nonzero(q_next != moved, axis=-1)


def reset_command(q: np.ndarray, q_reset: np.ndarray, gain_per_s) -> np.ndarray:
    """Reset mode: u = g·(q_reset − q)."""
    return gain_per_s * (q_reset - q)


def adaptive_lambda(sigma_min, lam_max, sigma_threshold) -> np.ndarray:
    """Adaptive damping: λ = λ_max·√(1 − (σ_min/ε)²) where σ_min < ε, else 0."""
    ratio = np.minimum(sigma_min / sigma_threshold, 1.0)
    return np.where(sigma_min < sigma_threshold, lam_max * np.sqrt(1.0 - ratio * ratio), 0.0)


class Manipulability(NamedTuple):
    w: np.ndarray  # √det(J Jᵀ)
    w_position: np.ndarray  # √det(J_p J_pᵀ)
    w_orientation: np.ndarray  # √det(J_o J_oᵀ)
    sigma: np.ndarray  # (..., 6) singular values, descending
    kappa: np.ndarray  # σ_max/σ_min, inf where σ_min = 0


def manipulability(J: np.ndarray) -> Manipulability:
    """The monitoring quantities by their definitions, with LAPACK."""
    sigma = np.linalg.svd(J, compute_uv=False)
    gauges = [
        np.sqrt(np.maximum(np.linalg.det(M @ np.swapaxes(M, -1, -2)), 0.0))
        for M in (J, J[..., :3, :], J[..., 3:, :])
    ]
    with np.errstate(divide="ignore"):
        kappa = np.where(sigma[..., -1] > 0, sigma[..., 0] / sigma[..., -1], np.inf)
    return Manipulability(*gauges, sigma, kappa)


class Step(NamedTuple):
    e_pos: np.ndarray
    e_ori: np.ndarray
    u: np.ndarray
    qd: np.ndarray
    q_next: np.ndarray
    saturated: np.ndarray
    limit_hits: np.ndarray
    fallback: np.ndarray


def step(q, t_c, quat_c, J, t_d, quat_d, K_position, K_orientation, lam, v_max, scale, dt_s, q_lower, q_upper,
         reset=False, q_reset=0.0, reset_gain_per_s=1.0) -> Step:  # fmt: skip
    """One step of the page, "One step of the law" and "Reset mode", for a batch: every argument (...)
    or (..., n) as the page names it; ``scale`` and ``reset`` bool (...)."""
    e_pos = t_d - t_c
    e_ori = orientation_error(quat_d, quat_c)
    law = dls(J, weighted_error(e_pos, e_ori, K_position, K_orientation), lam)
    reset = np.broadcast_to(reset, law.fallback.shape)
    u = np.where(reset[..., None], reset_command(q, q_reset, np.asarray(reset_gain_per_s)[..., None]), law.u)
    clipped, scaled = limit_clip(u, v_max), limit_scale(u, v_max)
    scale = np.broadcast_to(scale, law.fallback.shape)
    qd = np.where(scale[..., None], scaled.qd, clipped.qd)
    q_next, hits = integrate(q, qd, np.asarray(dt_s)[..., None], q_lower, q_upper)
    saturated = np.where(scale, scaled.saturated, clipped.saturated)
    return Step(e_pos, e_ori, u, qd, q_next, saturated, hits, law.fallback & ~reset)
