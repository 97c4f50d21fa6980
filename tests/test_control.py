"""Properties of the compiled control law (urvel.control), and its agreement with tests/reference_law.py."""

import numpy as np
import pinocchio as pin
import pytest
import reference_law as ref

from urvel import control
from urvel.control.damping import chiaverini
from urvel.robots import load_robot
from urvel.robots.kinematics import Kinematics, quat_wxyz_from_matrix

rng = np.random.default_rng(7)
NV = 6
REGULAR_Q = [0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0]
SINGULAR_1 = [0.0, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0]
SINGULAR_2 = [np.pi / 3, 0.0, 0.0, -np.pi / 2, 0.0, 0.0]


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


def quats(R: np.ndarray) -> np.ndarray:
    return np.array([quat_wxyz_from_matrix(m) for m in R])


def pose_xyzquat(quat_wxyz: np.ndarray, position=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Pinocchio's x y z qx qy qz qw."""
    w, x, y, z = quat_wxyz
    return np.array([*position, x, y, z, w])


def compiled_errors(q_d: np.ndarray, q_c: np.ndarray) -> np.ndarray:
    return np.array([control.orientation_error(a, pose_xyzquat(b)) for a, b in zip(q_d, q_c, strict=True)])


def test_quaternion_error_is_rotation_vector_of_relative_rotation():
    """e_ori equals the rotation vector of R_d R_cᵀ to 1e-12 on 10 000 random pairs, θ within 1e-6 of π included."""
    R_d, R_c, r = rotation_pairs(10_000)
    e = compiled_errors(quats(R_d), quats(R_c))
    assert np.abs(e - r).max() < 1e-12
    near_pi = np.linalg.norm(r, axis=1) > np.pi - 1e-6
    assert near_pi.sum() > 3000 and np.abs(e[near_pi] - r[near_pi]).max() < 1e-12


def test_quaternion_error_agrees_with_pinocchio_log3_and_the_reference():
    """e_ori agrees with pin.log3(R_d R_cᵀ) (which loses digits near π, hence 1e-9 there), and with the
    reference bit for bit."""
    R_d, R_c, r = rotation_pairs(3000)
    q_d, q_c = quats(R_d), quats(R_c)
    e = compiled_errors(q_d, q_c)
    log3 = np.array([pin.log3(a @ b.T) for a, b in zip(R_d, R_c, strict=True)])
    far = np.linalg.norm(r, axis=1) < np.pi - 0.1
    assert np.abs(e[far] - log3[far]).max() < 1e-12
    assert np.abs(e - log3).max() < 1e-9
    assert np.array_equal(e, ref.orientation_error(q_d, q_c))


def test_quaternion_error_invariant_under_sign_flip():
    """q and −q are the same orientation: flipping either quaternion leaves e_ori unchanged."""
    R_d, R_c, _ = rotation_pairs(2000)
    q_d, q_c = quats(R_d), quats(R_c)
    e = compiled_errors(q_d, q_c)
    for flipped in (compiled_errors(-q_d, q_c), compiled_errors(q_d, -q_c)):
        assert np.abs(flipped - e).max() < 1e-12


def test_orientation_error_zero_for_equal_rotations():
    """Equal orientations give exactly zero error (the θ < 1e-10 branch)."""
    q = quat_wxyz_from_matrix(random_rotations(1)[0])
    assert np.array_equal(control.orientation_error(q, pose_xyzquat(q)), np.zeros(3))


def random_batch(B: int) -> dict:
    """Random inputs of one step for B runs, in the page's names: a quarter with λ = 0, a tenth with a
    rank-5 J (so λ = 0 falls back), a tenth in reset mode; velocity and position limits that bind."""
    J = rng.normal(size=(B, 6, NV))
    J[: B // 10, 5] = J[: B // 10, 0] + J[: B // 10, 1]  # rank 5
    lam = np.where(rng.uniform(size=B) < 0.25, 0.0, rng.uniform(0.001, 0.3, B))
    lam[: B // 10 : 2] = 0.0
    A, C = rng.normal(size=(B, 3, 3)), rng.normal(size=(B, 3, 3))
    q = rng.uniform(-3, 3, (B, NV))
    return dict(
        q=q,
        t_c=rng.normal(size=(B, 3)),
        quat_c=quats(random_rotations(B)),
        J=J,
        t_d=rng.normal(size=(B, 3)),
        quat_d=quats(random_rotations(B)),
        K_position=A @ np.swapaxes(A, 1, 2),
        K_orientation=C @ np.swapaxes(C, 1, 2),
        lam=lam,
        v_max=rng.uniform(0.1, 30.0, (B, NV)),
        scale=rng.uniform(size=B) < 0.5,
        dt_s=rng.choice([0.001, 0.002, 0.01], B),
        q_lower=q - rng.uniform(0, 0.01, (B, NV)),
        q_upper=q + rng.uniform(0, 0.01, (B, NV)),
        reset=rng.uniform(size=B) < 0.1,
        q_reset=rng.uniform(-1, 1, (B, NV)),
        reset_gain_per_s=rng.uniform(0.5, 2.0, B),
    )


def compiled_step(x: dict) -> tuple[np.ndarray, np.ndarray]:
    """One Controller.step on the inputs ``x`` (random_batch's names); returns (record, runs) after it."""
    B = len(x["q"])
    runs, record = np.zeros(B, control.run_dtype(NV)), np.zeros(B, control.record_dtype(NV))
    for name in ("q", "K_position", "K_orientation", "lam", "dt_s", "q_lower", "q_upper", "q_reset", "reset"):
        runs[name] = x[name]
    runs["goal_position"], runs["goal_quat_wxyz"] = x["t_d"], x["quat_d"]
    runs["v_max_rad_s"], runs["scale_limit"], runs["reset_gain_per_s"] = (
        x["v_max"],
        x["scale"],
        x["reset_gain_per_s"],
    )
    runs["frob2_bound"] = (x["J"] ** 2).sum(axis=(1, 2))
    X = np.concatenate([x["t_c"], x["quat_c"][:, 1:], x["quat_c"][:, :1]], axis=1)
    control.Controller(runs).step(np.ascontiguousarray(x["J"]), X, record)
    return record, runs


def test_law_equals_reference_bit_for_bit_on_random_batches():
    """On 2000 random runs the compiled step gives the reference's errors, command, limited command,
    q_{k+1} and flags bit for bit; the fallback (pinv) steps included. The only exception allowed is a
    step the law hands to the exact test that then does not fall back (solved by LU): to 1e-9 there."""
    x = random_batch(2000)
    record, runs = compiled_step(x)
    want = ref.step(**x)
    assert want.fallback.sum() >= 50 and want.saturated.any() and want.limit_hits.any() and x["reset"].any()
    lu = runs["pending"] & ~record["fallback"]
    assert lu.sum() <= 20
    got = dict(e_pos=record["e_pos"], e_ori=record["e_ori"], u=record["u"], qd=record["qd"], q_next=runs["q"],
               saturated=record["saturated"], limit_hits=record["limit_hits"], fallback=record["fallback"])  # fmt: skip
    for name, a in got.items():
        b = getattr(want, name)
        assert np.array_equal(a[~lu], b[~lu]), name
        assert np.allclose(a[lu], b[lu], rtol=1e-9, atol=1e-12), name
    assert np.array_equal(record["lam"], x["lam"]) and np.array_equal(record["reset"], x["reset"])


def test_reference_solve_is_the_formula():
    """The reference's DLS (Cholesky, in the law's order) is Jᵀ(J Jᵀ + 2λ²I)⁻¹e to 1e-12, factor 2
    included; without the 2 it is not."""
    J, e = rng.normal(size=(200, 6, NV)), rng.normal(size=(200, 6))
    lam = rng.uniform(0.01, 0.3, 200)
    got = ref.dls(J, e, lam).u
    for factor, equal in ((2.0, True), (1.0, False)):
        A = J @ np.swapaxes(J, 1, 2) + factor * lam[:, None, None] ** 2 * np.eye(6)
        u = (np.swapaxes(J, 1, 2) @ np.linalg.solve(A, e[..., None]))[..., 0]
        close = np.abs(got - u).max(axis=1) <= 1e-12 * np.abs(u).max(axis=1)
        assert close.all() if equal else not close.any()


def jacobian(q) -> np.ndarray:
    return Kinematics(load_robot("ur3e")).jacobian(np.asarray(q, dtype=float))


def law_on(J: np.ndarray, e: np.ndarray, lam) -> tuple[np.ndarray, np.ndarray]:
    """The compiled law's unlimited command for each J (B, 6, nv) and task error e (B, 6), K = I: the
    tool at the origin, the goal at e. Returns (u, e as the law measured it), and the fallback flags."""
    B = len(J)
    R_goal = np.array([pin.exp3(r) for r in e[:, 3:]])
    x = dict(q=np.zeros((B, NV)), t_c=np.zeros((B, 3)), quat_c=np.tile([1.0, 0, 0, 0], (B, 1)), J=J, t_d=e[:, :3],
             quat_d=quats(R_goal), K_position=np.tile(np.eye(3), (B, 1, 1)), K_orientation=np.tile(np.eye(3), (B, 1, 1)),
             lam=np.broadcast_to(lam, B), v_max=np.full((B, NV), np.inf), scale=np.zeros(B, bool), dt_s=np.full(B, 0.002),
             q_lower=np.full((B, NV), -np.inf), q_upper=np.full((B, NV), np.inf), reset=np.zeros(B, bool),
             q_reset=np.zeros((B, NV)), reset_gain_per_s=np.ones(B))  # fmt: skip
    record, _ = compiled_step(x)
    return record["u"], np.concatenate([record["e_pos"], record["e_ori"]], axis=1), record["fallback"]


def test_dls_tends_to_pinv_as_lambda_vanishes():
    """Jᵀ(JJᵀ + 2λ²I)⁻¹ e → pinv(J) e as λ → 0 at a regular configuration, with error O(λ²)."""
    J = np.tile(jacobian(REGULAR_Q), (3, 1, 1))
    u, e, fallback = law_on(J, np.tile(rng.uniform(-0.1, 0.1, 6), (3, 1)), np.array([1e-2, 1e-3, 1e-4]))
    exact = (np.linalg.pinv(J) @ e[..., None])[..., 0]
    gaps = np.abs(u - exact).max(axis=1)
    assert not fallback.any() and gaps[0] > gaps[1] > gaps[2]
    assert gaps[2] < 1e-6 * np.abs(exact).max()
    assert gaps[1] / gaps[2] > 50  # quadratic in λ: a factor 10 in λ gives ~100 in the gap


@pytest.mark.parametrize("q", [SINGULAR_1, SINGULAR_2], ids=["singular_1", "singular_2"])
def test_dls_at_singularity_with_zero_lambda_is_finite_and_counted(q):
    """λ = 0 at an exact singularity: a finite minimum-norm command pinv(J)·e, flagged as a fallback;
    λ = 0.05 at the same configuration does not fall back."""
    J = np.tile(jacobian(q), (2, 1, 1))
    u, e, fallback = law_on(J, np.tile(rng.uniform(-0.1, 0.1, 6), (2, 1)), np.array([0.0, 0.05]))
    assert np.all(np.isfinite(u)) and fallback.tolist() == [True, False]
    assert np.array_equal(u[0], ref.dls(J[0], e[0], 0.0).u)
    assert np.allclose(u[0], np.linalg.pinv(J[0], rcond=1e-12) @ e[0], rtol=1e-12, atol=1e-14)


def test_batch_flags_only_singular_members():
    """In a batch at λ = 0, only the singular members fall back, and every command is finite."""
    J = np.stack([jacobian(REGULAR_Q), jacobian(SINGULAR_1), jacobian(SINGULAR_2)])
    u, _, fallback = law_on(J, rng.uniform(-0.1, 0.1, (3, 6)), 0.0)
    assert fallback.tolist() == [False, True, True] and np.all(np.isfinite(u))


def limited(u: np.ndarray, v_max: np.ndarray, scale: bool) -> tuple[np.ndarray, np.ndarray]:
    """The compiled law's velocity limit on commands u (B, nv): reset mode with q_reset = u, q = 0, g = 1."""
    B = len(u)
    x = random_batch(B)
    x.update(q=np.zeros((B, NV)), q_reset=u, reset_gain_per_s=np.ones(B), reset=np.ones(B, bool), v_max=v_max,
             scale=np.full(B, scale), q_lower=np.full((B, NV), -np.inf), q_upper=np.full((B, NV), np.inf))  # fmt: skip
    record, _ = compiled_step(x)
    assert np.array_equal(record["u"], u)
    return record["qd"], record["saturated"]


def test_scale_keeps_direction_and_clip_bounds_each_joint():
    """`scale` keeps u's direction within the limits; `clip` bounds every joint but bends the direction."""
    v = np.full((200, NV), 0.7)
    u = rng.normal(scale=2.0, size=(200, NV))
    scaled, scaled_sat = limited(u, v, True)
    clipped, _ = limited(u, v, False)
    assert np.all(np.abs(scaled) <= v + 1e-15) and np.all(np.abs(clipped) <= v)
    cos = (scaled * u).sum(1) / (np.linalg.norm(scaled, axis=1) * np.linalg.norm(u, axis=1))
    assert np.allclose(cos, 1.0, atol=1e-12)
    assert np.array_equal(scaled_sat, np.any(np.abs(u) > v, axis=1))
    bent = np.array([[2.0, 0.6, 0, 0, 0, 0]])
    qd, _ = limited(bent, v[:1], False)
    assert (qd @ bent.T).item() / (np.linalg.norm(qd) * np.linalg.norm(bent)) < 0.99


@pytest.mark.parametrize("scale", [False, True], ids=["clip", "scale"])
def test_limits_leave_small_commands_untouched(scale):
    """Below the limit neither mode changes u, and neither reports saturation."""
    u = rng.uniform(-0.69, 0.69, size=(50, NV))
    qd, saturated = limited(u, np.full((50, NV), 0.7), scale)
    assert np.array_equal(qd, u) and not saturated.any()


def test_adaptive_lambda_is_zero_above_threshold_and_lambda_max_at_singularity():
    """Chiaverini: λ = 0 for σ_min ≥ ε, λ_max at σ_min = 0, monotone in between; as the reference."""
    sigma = np.array([0.0, 0.01, 0.03, 0.049, 0.05, 0.2])
    lam = chiaverini(sigma, 0.1, 0.05)
    assert lam[0] == pytest.approx(0.1) and lam[-1] == 0.0 and lam[-2] == 0.0
    assert np.all(np.diff(lam[:4]) < 0)
    assert np.array_equal(lam, ref.adaptive_lambda(sigma, 0.1, 0.05))


def monitored(J: np.ndarray) -> control.Monitoring:
    """The compiled monitoring of each J (n, 6, nv), as one run of n steps."""
    m = control.monitor(J[None], np.eye(6)[None].copy())
    return control.Monitoring(*(a[0] for a in m))


def test_monitoring_matches_determinant_definitions():
    """w, w_position, w_orientation equal √det(J Jᵀ), √det(J_p J_pᵀ), √det(J_o J_oᵀ); σ the SVD's; κ = σ_max/σ_min."""
    J = np.stack([jacobian(rng.uniform(-np.pi, np.pi, NV)) for _ in range(50)])
    got, want = monitored(J), ref.manipulability(J)
    for name in ("w", "w_position", "w_orientation", "kappa"):
        assert np.allclose(getattr(got, name), getattr(want, name), rtol=1e-9, atol=0), name
    assert np.abs(got.sigma - want.sigma).max() <= 1e-12 * want.sigma.max()


def test_singular_values_at_the_documented_singular_configurations():
    """UR3e singular values at the exercise's singular configurations are docs/control-law.md's."""
    s1, s2 = monitored(np.stack([jacobian(SINGULAR_1), jacobian(SINGULAR_2)])).sigma
    assert np.allclose(s1[:3], [2.0566, 1.4313, 0.4127], atol=1e-4) and np.all(s1[3:] < 1e-12)
    assert np.allclose(s2[:4], [2.0553, 1.1592, 1.0047, 0.4062], atol=1e-4) and np.all(s2[4:] < 1e-12)
    assert control.sigma_min(jacobian(REGULAR_Q)) == pytest.approx(0.122, abs=5e-4)
