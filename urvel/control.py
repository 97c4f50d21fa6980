"""The control law of SPEC §1, as pure functions.

Every function takes arrays with any leading batch shape ``(...)``: one sample, or many runs stepped
together by the simulation. Quaternions are ``[w, x, y, z]`` (scalar first, as the exercise writes them).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

THETA_EPS_RAD = 1e-10  # below this angle the orientation error is zero
FALLBACK_RATIO = 1e-12  # eigenvalue ratio of (J Jᵀ + 2λ²I) below which DLS falls back to the SVD pinv


def orientation_error(quat_desired: np.ndarray, quat_current: np.ndarray) -> np.ndarray:
    """The exercise's quaternion error, the rotation vector of R_d R_cᵀ in base axes [rad].

    quat_*: (..., 4) unit quaternions [w, x, y, z]. Returns (..., 3).
    """
    # Written per component: elementwise ufuncs round the same whatever the batch size or memory
    # layout, so a run gives the same bits alone or stepped with others (einsum and cross do not).
    w_d, x_d, y_d, z_d = (quat_desired[..., i] for i in range(4))
    w_c, x_c, y_c, z_c = (
        quat_current[..., 0],
        -quat_current[..., 1],
        -quat_current[..., 2],
        -quat_current[..., 3],
    )
    w_e = w_d * w_c - (x_d * x_c + y_d * y_c + z_d * z_c)
    v_e = np.stack(
        [
            w_d * x_c + w_c * x_d + (y_d * z_c - z_d * y_c),
            w_d * y_c + w_c * y_d + (z_d * x_c - x_d * z_c),
            w_d * z_c + w_c * z_d + (x_d * y_c - y_d * x_c),
        ],
        axis=-1,
    )
    flip = w_e < 0  # shortest rotation: q and −q are the same orientation
    w_e = np.where(flip, -w_e, w_e)
    v_e = np.where(flip[..., None], -v_e, v_e)
    nv = np.sqrt(v_e[..., 0] * v_e[..., 0] + v_e[..., 1] * v_e[..., 1] + v_e[..., 2] * v_e[..., 2])
    theta = 2.0 * np.arctan2(nv, w_e)
    small = theta < THETA_EPS_RAD
    scale = np.where(small, 0.0, theta / np.where(small, 1.0, nv))
    return scale[..., None] * v_e


def weighted_error(
    e_pos: np.ndarray, e_ori: np.ndarray, K_position: np.ndarray, K_orientation: np.ndarray
) -> np.ndarray:
    """e = [K_position·e_pos; K_orientation·e_ori], ordered like Pinocchio's [v; ω] Jacobian.

    e_pos, e_ori: (..., 3); K_*: (..., 3, 3). Returns (..., 6).
    """
    return np.concatenate(
        [(K_position @ e_pos[..., None])[..., 0], (K_orientation @ e_ori[..., None])[..., 0]], axis=-1
    )


class DLSResult(NamedTuple):
    u: np.ndarray  # (..., nv) joint command [rad/s]
    fallback: np.ndarray  # (...,) bool: the SVD pseudoinverse was used


def dls(J: np.ndarray, e: np.ndarray, lam: np.ndarray | float) -> DLSResult:
    """u = Jᵀ (J Jᵀ + 2λ² I)⁻¹ e, the exercise's damped least squares (note the factor 2).

    Where the smallest eigenvalue of J Jᵀ + 2λ²I is below 1e-12 times the largest, use the minimum-norm
    solution pinv(J)·e instead (singular values below 1e-12·σ_max are zero), so λ = 0 at a singularity
    gives a finite command. J: (..., 6, nv); e: (..., 6); lam: scalar or (...,).
    """
    J = np.asarray(J, dtype=float)
    damping = 2.0 * np.square(np.asarray(lam, dtype=float))
    A = J @ np.swapaxes(J, -1, -2)
    A = A + damping[..., None, None] * np.eye(J.shape[-2])
    # The eigenvalues of A lie in [2λ², ‖J‖²_F + 2λ²]: where 2λ² clears the ratio no eigen-solve is needed.
    frob2 = np.einsum("...ij,...ij->...", J, J)
    maybe = damping < FALLBACK_RATIO * (frob2 + damping)
    fallback = np.zeros(J.shape[:-2], dtype=bool)
    if np.any(maybe):
        eig = np.linalg.eigvalsh(A[maybe])
        fallback[maybe] = eig[..., 0] < FALLBACK_RATIO * eig[..., -1]
    solvable = ~fallback
    u = np.empty(J.shape[:-2] + J.shape[-1:])
    if np.all(solvable):
        u[...] = _solve(J, A, e)
    else:
        u[solvable] = _solve(J[solvable], A[solvable], e[solvable])
        u[fallback] = (np.linalg.pinv(J[fallback], rcond=FALLBACK_RATIO) @ e[fallback][..., None])[..., 0]
    return DLSResult(u, fallback)


def _solve(J: np.ndarray, A: np.ndarray, e: np.ndarray) -> np.ndarray:
    y = np.linalg.solve(A, e[..., None])
    return (np.swapaxes(J, -1, -2) @ y)[..., 0]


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


def limit_scale(u: np.ndarray, v_max: np.ndarray) -> Limited:
    """qd = s·u with s = min(1, min_i v_i/|u_i|): keeps the direction of u."""
    with np.errstate(divide="ignore"):
        s = np.minimum(1.0, np.min(v_max / np.abs(u), axis=-1))
    qd = s[..., None] * u
    return Limited(qd, s < 1.0)


class Manipulability(NamedTuple):
    w: np.ndarray  # (...,) √det(J Jᵀ)
    w_position: np.ndarray  # (...,) √det(J_p J_pᵀ)
    w_orientation: np.ndarray  # (...,) √det(J_o J_oᵀ)
    sigma: np.ndarray  # (..., 6) singular values of J, descending
    kappa: np.ndarray  # (...,) σ_max/σ_min, inf where σ_min = 0


def manipulability(J: np.ndarray) -> Manipulability:
    """The exercise's gauges from the singular values: √det(M Mᵀ) is the product of M's singular values."""
    sigma = np.linalg.svd(J, compute_uv=False)
    sigma_p = np.linalg.svd(J[..., :3, :], compute_uv=False)
    sigma_o = np.linalg.svd(J[..., 3:, :], compute_uv=False)
    with np.errstate(divide="ignore"):
        kappa = np.where(sigma[..., -1] > 0, sigma[..., 0] / sigma[..., -1], np.inf)
    return Manipulability(sigma.prod(-1), sigma_p.prod(-1), sigma_o.prod(-1), sigma, kappa)
