"""Properties of the control law (SPEC §1)."""

import numpy as np
import pinocchio as pin
import pytest

from urvel import control
from urvel.kinematics import quat_wxyz_from_matrix
from urvel.robots import load_robot

rng = np.random.default_rng(7)


def random_rotations(n: int) -> np.ndarray:
    q = rng.normal(size=(n, 4))
    return np.array([pin.Quaternion(*(v / np.linalg.norm(v))).toRotationMatrix() for v in q])


def rotation_pairs(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random (R_d, R_c, r) with R_d = exp(r)·R_c, so r is the exact rotation vector of R_d R_cᵀ.

    θ = |r| is uniform on [0, π) for two thirds of the pairs and within 1e-6 of π for the rest.
    """
    R_c = random_rotations(n)
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    theta = np.where(
        np.arange(n) % 3 == 0, np.pi - rng.uniform(0, 1e-6, size=n), rng.uniform(0, np.pi, size=n)
    )
    r = axes * theta[:, None]
    R_d = np.array([pin.exp3(v) @ R for v, R in zip(r, R_c, strict=True)])
    return R_d, R_c, r


def _errors(R_d: np.ndarray, R_c: np.ndarray) -> np.ndarray:
    q_d = np.array([quat_wxyz_from_matrix(R) for R in R_d])
    q_c = np.array([quat_wxyz_from_matrix(R) for R in R_c])
    return control.orientation_error(q_d, q_c)


def test_quaternion_error_is_rotation_vector_of_relative_rotation():
    """e_ori equals the rotation vector of R_d R_cᵀ to 1e-12 on 10 000 random pairs, θ within 1e-6 of π included."""
    R_d, R_c, r = rotation_pairs(10_000)
    e = _errors(R_d, R_c)
    assert np.abs(e - r).max() < 1e-12
    near_pi = np.linalg.norm(r, axis=1) > np.pi - 1e-6
    assert near_pi.sum() > 3000 and np.abs(e[near_pi] - r[near_pi]).max() < 1e-12


def test_quaternion_error_agrees_with_pinocchio_log3():
    """e_ori agrees with pin.log3(R_d R_cᵀ); log3 itself loses digits near π, hence 1e-9 there."""
    R_d, R_c, r = rotation_pairs(3000)
    e = _errors(R_d, R_c)
    log3 = np.array([pin.log3(a @ b.T) for a, b in zip(R_d, R_c, strict=True)])
    far = np.linalg.norm(r, axis=1) < np.pi - 0.1
    assert np.abs(e[far] - log3[far]).max() < 1e-12
    assert np.abs(e - log3).max() < 1e-9


def test_quaternion_error_invariant_under_sign_flip():
    """q and −q are the same orientation: flipping either quaternion leaves e_ori unchanged."""
    R_d, R_c, _ = rotation_pairs(2000)
    q_d = np.array([quat_wxyz_from_matrix(R) for R in R_d])
    q_c = np.array([quat_wxyz_from_matrix(R) for R in R_c])
    e = control.orientation_error(q_d, q_c)
    for flipped in (control.orientation_error(-q_d, q_c), control.orientation_error(q_d, -q_c)):
        assert np.abs(flipped - e).max() < 1e-12


def test_orientation_error_zero_for_equal_rotations():
    """Equal orientations give exactly zero error (the θ < 1e-10 branch)."""
    q = quat_wxyz_from_matrix(random_rotations(1)[0])
    assert np.array_equal(control.orientation_error(q, q), np.zeros(3))


def test_weighted_error_orders_position_first_and_applies_full_matrices():
    """e = [K_p e_pos; K_o e_ori] with full 3×3 weights."""
    K_p, K_o = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    e_pos, e_ori = rng.normal(size=3), rng.normal(size=3)
    e = control.weighted_error(e_pos, e_ori, K_p, K_o)
    assert np.allclose(e, np.concatenate([K_p @ e_pos, K_o @ e_ori]), atol=1e-15)


def _jacobian(q):
    from urvel.kinematics import Kinematics

    return Kinematics(load_robot("ur3e")).jacobian(np.asarray(q, dtype=float))


REGULAR_Q = [0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0]
SINGULAR_1 = [0.0, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0]
SINGULAR_2 = [np.pi / 3, 0.0, 0.0, -np.pi / 2, 0.0, 0.0]


def test_dls_tends_to_pinv_as_lambda_vanishes():
    """Jᵀ(JJᵀ + 2λ²I)⁻¹ e → pinv(J) e as λ → 0 at a regular configuration, with error O(λ²)."""
    J = _jacobian(REGULAR_Q)
    e = rng.normal(size=6)
    exact = np.linalg.pinv(J) @ e
    gaps = [np.abs(control.dls(J, e, lam).u - exact).max() for lam in (1e-2, 1e-3, 1e-4)]
    assert gaps[0] > gaps[1] > gaps[2]
    assert gaps[2] < 1e-6 * np.abs(exact).max()
    assert gaps[1] / gaps[2] > 50  # quadratic in λ: a factor 10 in λ gives ~100 in the gap


def test_dls_matches_formula_with_factor_two():
    """With λ > 0 the command is exactly Jᵀ(JJᵀ + 2λ²I)⁻¹ e (the exercise's factor 2)."""
    J, e, lam = _jacobian(REGULAR_Q), rng.normal(size=6), 0.1
    expected = J.T @ np.linalg.solve(J @ J.T + 2 * lam**2 * np.eye(6), e)
    assert np.allclose(control.dls(J, e, lam).u, expected, rtol=1e-12, atol=1e-14)
    not_two = J.T @ np.linalg.solve(J @ J.T + lam**2 * np.eye(6), e)
    assert not np.allclose(control.dls(J, e, lam).u, not_two, rtol=1e-6)


@pytest.mark.parametrize("q", [SINGULAR_1, SINGULAR_2], ids=["singular_1", "singular_2"])
def test_dls_at_singularity_with_zero_lambda_is_finite_and_counted(q):
    """λ = 0 at an exact singularity: finite minimum-norm command, and the fallback is flagged."""
    J = _jacobian(q)
    e = rng.normal(size=6)
    res = control.dls(J, e, 0.0)
    assert np.all(np.isfinite(res.u))
    assert bool(res.fallback)
    assert np.allclose(res.u, np.linalg.pinv(J, rcond=1e-12) @ e)
    damped = control.dls(J, e, 0.05)
    assert not bool(damped.fallback)


def test_dls_batch_flags_only_singular_members():
    """In a batch, only the singular members fall back."""
    J = np.stack([_jacobian(REGULAR_Q), _jacobian(SINGULAR_1), _jacobian(SINGULAR_2)])
    res = control.dls(J, rng.normal(size=(3, 6)), np.zeros(3))
    assert res.fallback.tolist() == [False, True, True]
    assert np.all(np.isfinite(res.u))


def test_scale_keeps_direction_and_clip_bounds_each_joint():
    """`scale` keeps u's direction within the limits; `clip` bounds every joint but bends the direction."""
    v = np.full(6, 0.7)
    for _ in range(200):
        u = rng.normal(scale=2.0, size=6)
        scaled = control.limit_scale(u, v)
        clipped = control.limit_clip(u, v)
        assert np.all(np.abs(scaled.qd) <= v + 1e-15) and np.all(np.abs(clipped.qd) <= v)
        cos = scaled.qd @ u / (np.linalg.norm(scaled.qd) * np.linalg.norm(u))
        assert cos == pytest.approx(1.0, abs=1e-12)
        assert bool(scaled.saturated) == bool(np.any(np.abs(u) > v))
    u = np.array([2.0, 0.6, 0, 0, 0, 0])
    clipped = control.limit_clip(u, v).qd
    assert clipped @ u / (np.linalg.norm(clipped) * np.linalg.norm(u)) < 0.99


def test_limits_leave_small_commands_untouched():
    """Below the limit neither mode changes u, and neither reports saturation."""
    u = rng.uniform(-0.69, 0.69, size=6)
    for f in (control.limit_clip, control.limit_scale):
        out = f(u, np.full(6, 0.7))
        assert np.array_equal(out.qd, u) and not bool(out.saturated)


def test_adaptive_lambda_is_zero_above_threshold_and_lambda_max_at_singularity():
    """Chiaverini: λ = 0 for σ_min ≥ ε, λ_max at σ_min = 0, monotone in between."""
    sigma = np.array([0.0, 0.01, 0.03, 0.049, 0.05, 0.2])
    lam = control.adaptive_lambda(sigma, 0.1, 0.05)
    assert lam[0] == pytest.approx(0.1) and lam[-1] == 0.0 and lam[-2] == 0.0
    assert np.all(np.diff(lam[:4]) < 0)


def test_manipulability_matches_determinant_definitions():
    """w, w_position, w_orientation equal √det(J Jᵀ), √det(J_p J_pᵀ), √det(J_o J_oᵀ); κ = σ_max/σ_min."""
    J = _jacobian([0.3, -1.2, 1.5, -1.8, -1.5, 0.2])
    m = control.manipulability(J)
    assert m.w == pytest.approx(np.sqrt(np.linalg.det(J @ J.T)), rel=1e-9)
    assert m.w_position == pytest.approx(np.sqrt(np.linalg.det(J[:3] @ J[:3].T)), rel=1e-9)
    assert m.w_orientation == pytest.approx(np.sqrt(np.linalg.det(J[3:] @ J[3:].T)), rel=1e-9)
    assert m.kappa == pytest.approx(m.sigma[0] / m.sigma[-1])


def test_singular_values_match_facts():
    """UR3e singular values at the exercise's singular configurations match FACTS.md."""
    s1 = control.manipulability(_jacobian(SINGULAR_1)).sigma
    assert np.allclose(s1[:3], [2.0566, 1.4313, 0.4127], atol=1e-4) and np.all(s1[3:] < 1e-12)
    s2 = control.manipulability(_jacobian(SINGULAR_2)).sigma
    assert np.allclose(s2[:4], [2.0553, 1.1592, 1.0047, 0.4062], atol=1e-4) and np.all(s2[4:] < 1e-12)
