"""The control law of SPEC §1 for one step of B runs, compiled with numba.

Python pays about 0.5 µs per numpy call and 30 ns per float operation, and a step of the law is some
40 calls or 300 operations: 10 to 20 times the 1 µs that Pinocchio takes for the pose and Jacobian. So
the law runs here as one compiled call per step for the whole batch, and the simulation (simulate.py)
only calls Pinocchio per run around it. A run alone is a batch of one: it takes the same code and so
gives the same bits as inside any batch.

The arithmetic is SPEC §1 written out; control.py holds the same law as numpy functions, the reference
the tests compare against. The 6×6 system (J Jᵀ + 2λ²I) y = e is solved by Cholesky: the matrix is
symmetric positive definite wherever the fallback cannot be needed. Where it might be (λ so small that
2λ² does not bound the eigenvalue ratio, and the Cholesky factor does not either), the run is left
*pending*: simulate.py decides with control.dls (the exact eigenvalue test, and the SVD pseudoinverse
when it triggers), then ``apply_command`` limits and integrates that command.

Per-run parameters come in one float array ``par`` (B, P) with the columns ``PAR_*`` below, followed by
four blocks of nv values: v_max, q_lower, q_upper, q_reset. One array per role keeps the call cheap:
numba checks the type of every argument on every call.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from urvel.control import FALLBACK_RATIO, SAFE_MARGIN, THETA_EPS_RAD

# Columns of ``par``.
PAR_DAMPING = 0  # 2λ² of this step
PAR_CHECK = 1  # 1.0 where 2λ² alone does not rule the fallback out (control.needs_fallback_check)
PAR_RESET = 2  # 1.0 while reset mode is on
PAR_SCALE = 3  # 1.0 for the `scale` velocity limit, 0.0 for `clip`
PAR_DT = 4  # [s]
PAR_GAIN = 5  # reset gain [1/s]
PAR_BLOCKS = 6  # then v_max, q_lower, q_upper, q_reset: nv columns each

# Columns of a record row ``rec[b]``: q_k, qd_k, u_k (nv each), then e_pos, e_ori (3 each).
_RATIO_BOUND = SAFE_MARGIN * FALLBACK_RATIO  # see _inverse_frobenius2


def par_width(nv: int) -> int:
    return PAR_BLOCKS + 4 * nv


def rec_width(nv: int) -> int:
    return 3 * nv + 6


@njit(cache=True, inline="always")
def _orientation_error(goal, X, rec, c):
    """SPEC §1.2 into rec[c:c+3]. goal: x y z w qx qy qz; X: Pinocchio's x y z qx qy qz qw."""
    w_d, x_d, y_d, z_d = goal[3], goal[4], goal[5], goal[6]
    w_c, x_c, y_c, z_c = X[6], -X[3], -X[4], -X[5]  # q_c⁻¹ = [w_c, −v_c]
    w_e = w_d * w_c - ((x_d * x_c + y_d * y_c) + z_d * z_c)
    v_x = (w_d * x_c + w_c * x_d) + (y_d * z_c - z_d * y_c)
    v_y = (w_d * y_c + w_c * y_d) + (z_d * x_c - x_d * z_c)
    v_z = (w_d * z_c + w_c * z_d) + (x_d * y_c - y_d * x_c)
    if w_e < 0.0:  # the shortest rotation: q and −q are the same orientation
        w_e, v_x, v_y, v_z = -w_e, -v_x, -v_y, -v_z
    nv = math.sqrt((v_x * v_x + v_y * v_y) + v_z * v_z)
    theta = 2.0 * math.atan2(nv, w_e)
    scale = 0.0 if theta < THETA_EPS_RAD else theta / nv
    rec[c], rec[c + 1], rec[c + 2] = scale * v_x, scale * v_y, scale * v_z


@njit(cache=True)
def _cholesky_solve(A, e, y) -> bool:
    """Solve A y = e in place of A (its lower triangle becomes L); False if A is not positive definite."""
    n = A.shape[0]
    for i in range(n):
        for j in range(i + 1):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            if i == j:
                if not s > 0.0:
                    return False
                A[i, i] = math.sqrt(s)
            else:
                A[i, j] = s / A[j, j]
    for i in range(n):  # L z = e
        s = e[i]
        for k in range(i):
            s -= A[i, k] * y[k]
        y[i] = s / A[i, i]
    for i in range(n - 1, -1, -1):  # Lᵀ y = z
        s = y[i]
        for k in range(i + 1, n):
            s -= A[k, i] * y[k]
        y[i] = s / A[i, i]
    return True


@njit(cache=True)
def _inverse_frobenius2(L, z) -> float:
    """‖L⁻¹‖²_F for the Cholesky factor L (lower triangle of ``L``) of A = L Lᵀ.

    It bounds ‖A⁻¹‖₂ = 1/λ_min from above, and tr A bounds λ_max, so λ_min/λ_max ≥ 1/(‖L⁻¹‖²_F·tr A),
    within a factor n² of the truth: where that clears FALLBACK_RATIO (with SAFE_MARGIN to spare for
    rounding), the fallback cannot be needed and the Cholesky solution stands.
    """
    n = L.shape[0]
    total = 0.0
    for j in range(n):  # column j of L⁻¹: solve L z = e_j
        for i in range(j):
            z[i] = 0.0
        z[j] = 1.0 / L[j, j]
        total += z[j] * z[j]
        for i in range(j + 1, n):
            s = 0.0
            for k in range(j, i):
                s -= L[i, k] * z[k]
            z[i] = s / L[i, i]
            total += z[i] * z[i]
    return total


@njit(cache=True)
def _limit_and_integrate(q, par, rec, nv):
    """qd = limit(u) (SPEC §1.6) into rec; then q ← clamp(q + dt·qd) (§1.7). rec holds u already."""
    u0, qd0 = 2 * nv, nv
    v0, lo0, hi0 = PAR_BLOCKS, PAR_BLOCKS + nv, PAR_BLOCKS + 2 * nv
    s = 1.0
    if par[PAR_SCALE] != 0.0:  # s = min(1, min_i v_i/|u_i|)
        for i in range(nv):
            a = abs(rec[u0 + i])
            if a != 0.0 and par[v0 + i] / a < s:
                s = par[v0 + i] / a
    dt = par[PAR_DT]
    for i in range(nv):
        u = rec[u0 + i]
        if par[PAR_SCALE] != 0.0:
            qd = s * u
        else:  # np.clip: max with the lower bound, then min with the upper one
            qd = min(max(u, -par[v0 + i]), par[v0 + i])
        rec[qd0 + i] = qd
        q[i] = min(max(q[i] + dt * qd, par[lo0 + i]), par[hi0 + i])


@njit(cache=True, nogil=True)
def step(J, X, q, goal, K, par, rec, e_weighted, pending) -> int:
    """One step of every run b; returns how many are pending (see the module docstring).

    J (B, 6, nv) and X (B, 7): Pinocchio's Jacobian and tool pose at q_k. q (B, nv): q_k in, q_{k+1} out
    (pending runs keep q_k). goal (B, 7): x y z w qx qy qz. K (B, 2, 3, 3): K_position, K_orientation.
    rec (B, 3nv+6): the record row of this step. e_weighted (B, 6): the weighted error, for pending runs.
    """
    B, nv = q.shape
    A = np.empty((6, 6))
    y, z, e = np.empty(6), np.empty(6), np.empty(6)
    n_pending = 0
    for b in range(B):
        Jb, r, p = J[b], rec[b], par[b]
        pending[b] = False
        for i in range(nv):
            r[i] = q[b, i]
        e_pos0, e_ori0 = 3 * nv, 3 * nv + 3
        for i in range(3):
            r[e_pos0 + i] = goal[b, i] - X[b, i]
        _orientation_error(goal[b], X[b], r, e_ori0)
        u0 = 2 * nv
        if p[PAR_RESET] != 0.0:  # u = g·(q_reset − q)
            r0 = PAR_BLOCKS + 3 * nv
            for i in range(nv):
                r[u0 + i] = p[PAR_GAIN] * (p[r0 + i] - q[b, i])
            _limit_and_integrate(q[b], p, r, nv)
            continue
        for blk in range(2):  # e = [K_p e_pos; K_o e_ori], row i as (K_i0 v_0 + K_i1 v_1) + K_i2 v_2
            c = e_pos0 + 3 * blk
            v0, v1, v2 = r[c], r[c + 1], r[c + 2]
            for i in range(3):
                Ki = K[b, blk, i]
                e[3 * blk + i] = (Ki[0] * v0 + Ki[1] * v1) + Ki[2] * v2
        for i in range(6):  # A = J Jᵀ + 2λ² I
            for j in range(i + 1):
                s = 0.0
                for k in range(nv):
                    s += Jb[i, k] * Jb[j, k]
                A[i, j] = s
            A[i, i] += p[PAR_DAMPING]
        trace = 0.0
        for i in range(6):
            trace += A[i, i]
        solved = _cholesky_solve(A, e, y)
        if solved and p[PAR_CHECK] != 0.0:
            solved = _inverse_frobenius2(A, z) * trace * _RATIO_BOUND <= 1.0
        if not solved:  # the fallback may be needed: simulate.py decides
            pending[b] = True
            n_pending += 1
            for i in range(6):
                e_weighted[b, i] = e[i]
            continue
        for i in range(nv):  # u = Jᵀ y
            s = 0.0
            for k in range(6):
                s += Jb[k, i] * y[k]
            r[u0 + i] = s
        _limit_and_integrate(q[b], p, r, nv)
    return n_pending


@njit(cache=True)
def apply_command(q, par, rec, u):
    """For a pending run: store its command u, then limit and integrate as ``step`` does."""
    nv = q.shape[0]
    for i in range(nv):
        rec[2 * nv + i] = u[i]
    _limit_and_integrate(q, par, rec, nv)


@njit(cache=True)
def _row_volume(J, r0, out_basis) -> float:
    """√det(M Mᵀ) of the rows r0, r0+1, r0+2 of J by modified Gram–Schmidt, as control.row_volume."""
    nv = J.shape[1]
    volume = 1.0
    for a in range(3):
        for i in range(nv):
            out_basis[a, i] = J[r0 + a, i]
        for b in range(a):  # remove the components along the earlier unit directions, one at a time
            d = 0.0
            for i in range(nv):
                d += out_basis[a, i] * out_basis[b, i]
            for i in range(nv):
                out_basis[a, i] -= d * out_basis[b, i]
        s = 0.0
        for i in range(nv):
            s += out_basis[a, i] * out_basis[a, i]
        norm = math.sqrt(s)
        inv = 1.0 / norm if norm > 0.0 else 0.0
        for i in range(nv):
            out_basis[a, i] *= inv
        volume *= norm
    return volume


@njit(cache=True)
def _singular_values(J, Q, U, sigma):
    """The singular values of J (6, nv), descending, into sigma (min(6, nv),), by one-sided Jacobi.

    Rotations of pairs of rows of U = Q·J make them orthogonal; their norms are then the singular values.
    Q (6, 6), orthogonal, comes in as the rotation that orthogonalized the previous step's J and goes out
    as this step's: J moves little in a step, so Q·J starts nearly orthogonal and one or two sweeps
    finish it, instead of about six from J itself.
    """
    m, nv = J.shape
    for i in range(m):
        for k in range(nv):
            s = 0.0
            for j in range(m):
                s += Q[i, j] * J[j, k]
            U[i, k] = s
    d = np.empty(m)  # squared row norms, kept up to date through the rotations
    for _ in range(60):
        for i in range(m):  # recomputed each sweep, so that rounding in the updates cannot accumulate
            s = 0.0
            for k in range(nv):
                s += U[i, k] * U[i, k]
            d[i] = s
        rotated = False
        for p in range(m - 1):
            for q in range(p + 1, m):
                gamma = 0.0
                for k in range(nv):
                    gamma += U[p, k] * U[q, k]
                if gamma == 0.0 or abs(gamma) <= 1e-15 * math.sqrt(d[p] * d[q]):
                    continue
                rotated = True
                zeta = (d[q] - d[p]) / (2.0 * gamma)
                t = math.copysign(1.0, zeta) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = c * t
                for k in range(nv):
                    up, uq = U[p, k], U[q, k]
                    U[p, k] = c * up - s * uq
                    U[q, k] = s * up + c * uq
                for k in range(m):
                    up, uq = Q[p, k], Q[q, k]
                    Q[p, k] = c * up - s * uq
                    Q[q, k] = s * up + c * uq
                d[p] -= t * gamma
                d[q] += t * gamma
        if not rotated:
            break
    norms = np.empty(m)
    for i in range(m):
        s = 0.0
        for k in range(nv):
            s += U[i, k] * U[i, k]
        norms[i] = math.sqrt(s)
    norms.sort()
    for i in range(sigma.shape[0]):
        sigma[i] = norms[m - 1 - i]


@njit(cache=True, nogil=True)
def monitor(J, Q, sigma, w, w_position, w_orientation, kappa):
    """SPEC §1's monitoring quantities for J (B, n, 6, nv), n steps of B runs: σ (B, n, min(6, nv))
    descending, w = Πσ, the row-block volumes √det(J_p J_pᵀ) and √det(J_o J_oᵀ), and κ = σ_max/σ_min
    (inf where σ_min = 0). Q (B, 6, 6) carries each run's rotation from step to step (_singular_values):
    start it at the identity and pass it on from chunk to chunk."""
    B, n, m, nv = J.shape
    U = np.empty((m, nv))
    basis = np.empty((3, nv))
    for b in range(B):
        for i in range(n):
            Jbi, sig = J[b, i], sigma[b, i]
            _singular_values(Jbi, Q[b], U, sig)
            prod = 1.0
            for k in range(sig.shape[0]):
                prod *= sig[k]
            w[b, i] = prod
            w_position[b, i] = _row_volume(Jbi, 0, basis)
            w_orientation[b, i] = _row_volume(Jbi, 3, basis)
            last = sig[sig.shape[0] - 1]
            kappa[b, i] = sig[0] / last if last > 0.0 else np.inf


def warm_up(nv: int) -> None:
    """Call each compiled function once on dummy data: loading them from numba's cache (about 0.4 s in
    a new process, 5 s to compile after an install) then happens here, not in the first step."""
    B = 1
    q, par, rec = np.zeros((B, nv)), np.zeros((B, par_width(nv))), np.zeros((B, rec_width(nv)))
    J, X, goal = np.zeros((B, 6, nv)), np.zeros((B, 7)), np.zeros((B, 7))
    for i in range(min(6, nv)):  # a regular J, so that no step is left pending
        J[0, i, i] = 1.0
    X[0, 6] = goal[0, 3] = 1.0
    step(J, X, q, goal, np.zeros((B, 2, 3, 3)), par, rec[0:1], np.zeros((B, 6)), np.zeros(B, dtype=np.bool_))
    apply_command(q[0], par[0], rec[0], np.zeros(nv))
    k = min(6, nv)
    # A run alone hands monitor a contiguous J; a batch, a strided view of its step-major buffer.
    step_major = np.broadcast_to(J, (2, 2, 6, nv)).copy()  # (steps, runs, 6, nv)
    for J_runs in (J[None], np.swapaxes(step_major, 0, 1)):
        B_runs, n = J_runs.shape[:2]
        out = [np.zeros((B_runs, n, k))] + [np.zeros((B_runs, n)) for _ in range(4)]
        monitor(J_runs, np.tile(np.eye(6), (B_runs, 1, 1)), *out)
