"""One step of the control law for B runs, compiled with numba (docs/control-law.md, "One step").

For each run b, from q_k, its Jacobian J and tool pose (t_c, R_c), and the active goal (t_d, R_d):

    e_pos = t_d − t_c                                        [m]
    q_e   = q_d ⊗ q_c⁻¹ = [w_e, v_e], negated if w_e < 0      (the shorter way round)
    e_ori = θ·v_e/‖v_e‖,  θ = 2·atan2(‖v_e‖, w_e)             [rad], 0 if θ < 1e-10: log3(R_d R_cᵀ)
    e     = [K_position·e_pos; K_orientation·e_ori]          [m/s; rad/s]
    u     = Jᵀ y,  (J Jᵀ + 2λ²I) y = e                       [rad/s], y by Cholesky
    qd    = clip(u, −v, v)  or  s·u, s = min(1, min_i v_i/|u_i|)
    q    ← clamp(q + dt·qd, q_lower, q_upper)                [rad]

or, in reset mode, u = g·(q_reset − q) under the same limit. A kappa run's e is first scaled by
1 − h (h = ``slowdown``, control/strategies.py); an sdls or to_limit run (``external``) is left pending
with e, for Controller.step to command from the SVD of J. Where A = J Jᵀ + 2λ²I might be too
ill-conditioned to invert (control/fallback.py), the run is left *pending*: Controller.step gets its
command from ``fallback.resolve``, and ``apply_command`` limits and integrates it here.

Why compiled: Python pays about 0.5 µs per numpy call and 30 ns per float operation, and a step is some
40 calls or 300 operations, 10 to 20 times the 1 µs Pinocchio takes for J and the pose. So the law is
one compiled call per step for the whole batch; a run alone is a batch of one, the same code. Every sum
is written out in a fixed order (numba does not reorder floating-point arithmetic), and atan2 is libm's,
so a run gives the same bits alone as in any batch.

What remains of the call's cost is numba checking each argument's type: about 0.25 µs per plain array,
0.4 µs per structured array, 5 µs for a NamedTuple of seven arrays (measured on the 2-core VM). Hence
few arguments, two of them structured (control/params.py), where there were nine arrays. ``step`` also
takes the chunk's whole buffers and the row j to fill, and the last run's Pinocchio arrays as they are:
from Python, ``record[j]``, the two row views and the two stores into them cost 3 µs a step more than
these three extra arguments (measured).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from urvel.control.damping import two_lam_sq
from urvel.control.fallback import needs_check, ruled_out

THETA_EPS_RAD = 1e-10  # below this angle the orientation error is zero


@njit(cache=True, inline="always")
def _rotation_error(quat_d_wxyz, X):
    """e_ori (3-tuple) [rad] from q_d [w, x, y, z] and Pinocchio's pose X (x y z qx qy qz qw)."""
    w_d, x_d, y_d, z_d = quat_d_wxyz[0], quat_d_wxyz[1], quat_d_wxyz[2], quat_d_wxyz[3]
    w_c, x_c, y_c, z_c = X[6], -X[3], -X[4], -X[5]  # q_c⁻¹ = [w_c, −v_c]
    w_e = w_d * w_c - ((x_d * x_c + y_d * y_c) + z_d * z_c)
    v_x = (w_d * x_c + w_c * x_d) + (y_d * z_c - z_d * y_c)
    v_y = (w_d * y_c + w_c * y_d) + (z_d * x_c - x_d * z_c)
    v_z = (w_d * z_c + w_c * z_d) + (x_d * y_c - y_d * x_c)
    if w_e < 0.0:  # q and −q are the same orientation
        w_e, v_x, v_y, v_z = -w_e, -v_x, -v_y, -v_z
    norm_v = math.sqrt((v_x * v_x + v_y * v_y) + v_z * v_z)
    theta = 2.0 * math.atan2(norm_v, w_e)
    scale = 0.0 if theta < THETA_EPS_RAD else theta / norm_v
    return scale * v_x, scale * v_y, scale * v_z


@njit(cache=True)
def orientation_error(quat_d_wxyz, X):
    """e_ori (3,) [rad] of one pose: the rotation vector of R_d R_cᵀ, as ``step`` computes it."""
    out = np.empty(3)
    out[0], out[1], out[2] = _rotation_error(quat_d_wxyz, X)
    return out


@njit(cache=True, inline="always")
def _weigh(K, v, e, i0):
    """e[i0:i0+3] = K v, row i as (K_i0 v_0 + K_i1 v_1) + K_i2 v_2."""
    v0, v1, v2 = v[0], v[1], v[2]
    for i in range(3):
        e[i0 + i] = (K[i, 0] * v0 + K[i, 1] * v1) + K[i, 2] * v2


@njit(cache=True)
def weighted_error(K_position, e_pos, K_orientation, e_ori):
    """e (6,) = [K_position e_pos; K_orientation e_ori], summed in the order ``step`` sums them."""
    e = np.empty(6)
    _weigh(K_position, e_pos, e, 0)
    _weigh(K_orientation, e_ori, e, 3)
    return e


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
def _limit_and_integrate(run, sample):
    """qd = limit(u), then q ← clamp(q + dt·qd); with the flags saturated and limit_hits. u is set."""
    q, u, qd, v_max = run.q, sample.u, sample.qd, run.v_max_rad_s
    nv = q.shape[0]
    s = 1.0
    if run.scale_limit:  # s = min(1, min_i v_i/|u_i|)
        for i in range(nv):
            a = abs(u[i])
            if a != 0.0 and v_max[i] / a < s:
                s = v_max[i] / a
    saturated = s < 1.0
    hits = 0
    for i in range(nv):
        if run.scale_limit:
            qd[i] = s * u[i]
        else:  # np.clip: max with the lower bound, then min with the upper one
            qd[i] = min(max(u[i], -v_max[i]), v_max[i])
            saturated |= qd[i] != u[i]
        moved = q[i] + run.dt_s * qd[i]
        q[i] = min(max(moved, run.q_lower[i]), run.q_upper[i])
        hits += q[i] != moved
    sample.saturated = saturated
    sample.limit_hits = hits


@njit(cache=True, nogil=True)
def step(J_last, X_last, J_steps, X_steps, runs, records, j) -> int:
    """One step of every run b, row j of a chunk; returns how many are pending (Controller resolves them).

    J_steps (n, B, 6, nv), X_steps (n, B, 7): Pinocchio's Jacobian and tool pose at q_k, row j filled for
    runs 0 … B−2; J_last (6, nv) and X_last (7,), those of run B−1, are copied in here. runs (B,) of
    params.run_dtype: q_k in, q_{k+1} out (a pending run keeps q_k). records (n, B) of
    params.record_dtype: sample k is written to row j.
    """
    J_steps[j, -1] = J_last
    X_steps[j, -1] = X_last
    J, X, record = J_steps[j], X_steps[j], records[j]
    B = J.shape[0]
    A = np.empty((6, 6))
    y, z, e = np.empty(6), np.empty(6), np.empty(6)
    n_pending = 0
    for b in range(B):
        Jb, run, sample = J[b], runs[b], record[b]
        q, u = run.q, sample.u
        nv = q.shape[0]
        run.pending = False
        sample.fallback = False
        sample.lam, sample.goal, sample.reset = run.lam, run.goal, run.reset
        for i in range(nv):
            sample.q[i] = q[i]
        for i in range(3):
            sample.e_pos[i] = run.goal_position[i] - X[b, i]
        sample.e_ori[0], sample.e_ori[1], sample.e_ori[2] = _rotation_error(run.goal_quat_wxyz, X[b])
        if run.reset:  # u = g·(q_reset − q)
            for i in range(nv):
                u[i] = run.reset_gain_per_s * (run.q_reset[i] - q[i])
            _limit_and_integrate(run, sample)
            continue
        _weigh(run.K_position, sample.e_pos, e, 0)
        _weigh(run.K_orientation, sample.e_ori, e, 3)
        if run.slowdown != 0.0:  # the kappa policy (control/strategies.py): e ← (1 − h)·e, so u too
            keep = 1.0 - run.slowdown
            for i in range(6):
                e[i] *= keep
        if run.external:  # sdls, to_limit: Controller.step commands it from the SVD of J
            run.pending = True
            n_pending += 1
            for i in range(6):
                run.e_weighted[i] = e[i]
            continue
        two_lam_sq_k = two_lam_sq(run.lam)
        for i in range(6):  # A = J Jᵀ + 2λ² I
            for j in range(i + 1):
                s = 0.0
                for k in range(nv):
                    s += Jb[i, k] * Jb[j, k]
                A[i, j] = s
            A[i, i] += two_lam_sq_k
        trace = 0.0
        for i in range(6):
            trace += A[i, i]
        solved = _cholesky_solve(A, e, y)
        if solved and needs_check(two_lam_sq_k, run.frob2_bound):
            solved = ruled_out(A, trace, z)
        if not solved:  # the fallback may be needed: fallback.resolve decides
            run.pending = True
            n_pending += 1
            for i in range(6):
                run.e_weighted[i] = e[i]
            continue
        for i in range(nv):  # u = Jᵀ y
            s = 0.0
            for k in range(6):
                s += Jb[k, i] * y[k]
            u[i] = s
        _limit_and_integrate(run, sample)
    return n_pending


@njit(cache=True)
def apply_command(runs, record, b, u, fell_back):
    """For pending run b: store its command u (nv,) and the fallback flag, then limit and integrate."""
    run, sample = runs[b], record[b]
    for i in range(u.shape[0]):
        sample.u[i] = u[i]
    sample.fallback = fell_back
    _limit_and_integrate(run, sample)
