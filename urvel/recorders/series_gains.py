"""The gains active at each step, and the damped least-squares bound on the command they give.

For J† = Jᵀ(JJᵀ + 2λ²I)⁻¹ and the weighted error v = [K_p e_pos; K_o e_ori], write J = Σ σ_i a_i b_iᵀ
(its SVD). Then u = J†v = Σ σ_i/(σ_i² + 2λ²) (a_iᵀv) b_i, so

    ‖u‖ ≤ max_i σ_i/(σ_i² + 2λ²) · ‖v‖ ≤ ‖v‖ / (2√2 λ),

since f(σ) = σ/(σ² + 2λ²) has f'(σ) = (2λ² − σ²)/(σ² + 2λ²)², its maximum at σ = √2 λ, where it is
√2 λ / (4λ²) = 1/(2√2 λ). The bound holds whatever J is (a singular one too) and is met only when v
lies along a singular direction whose σ is exactly √2 λ.
"""

from __future__ import annotations

import numpy as np

from urvel.plan import Plan

ROOT8 = 2.0 * np.sqrt(2.0)


def gains_at(plan: Plan, step: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(which, K_p (M, 3, 3), K_o (M, 3, 3)): sample i runs with gains number ``which[i]``.

    Number 0 is the scenario's; each schedule event that sets weights at step s makes the next one from
    sample s on (events at a step apply before its sample, in file order, so the last one wins). The
    events are read once per plan (Plan.gains), not once per chunk.
    """
    g = plan.gains
    return np.searchsorted(g.steps, step, side="right"), g.K_position, g.K_orientation


def dls_bound_rad_s(
    plan: Plan, step: np.ndarray, e_pos_m: np.ndarray, e_ori_rad: np.ndarray, lam: np.ndarray
) -> np.ndarray:
    """Per sample, ‖v‖/(2√2 λ_k) [rad/s] with v = [K_p e_pos; K_o e_ori]; inf where λ_k = 0.

    The errors come as (3, n): a row per axis, a column per sample.
    """
    which, Kp, Ko = gains_at(plan, step)
    v2 = np.zeros(len(step))
    for g in range(len(Kp)):  # a handful of gain sets
        at = slice(None) if len(Kp) == 1 else which == g
        for K, e in ((Kp[g], e_pos_m[:, at]), (Ko[g], e_ori_rad[:, at])):
            for row in K:  # (K e)_i = Σ_j K_ij e_j, on whole rows of samples
                v_i = row[0] * e[0] + row[1] * e[1] + row[2] * e[2]
                v2[at] += v_i * v_i
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(lam > 0, np.sqrt(v2) / (ROOT8 * np.where(lam > 0, lam, 1.0)), np.inf)
