"""Properties of the closed loop and its step semantics (docs/control-law.md, "Step semantics")."""

import numpy as np
import pytest

from urvel.plan import build_plan
from urvel.robots import load_robot
from urvel.robots.kinematics import Kinematics
from urvel.scenario import validate
from urvel.simulate import run_arrays

START = [0.0, "-pi/2", "pi/2", "-pi/2", "-pi/2", 0.0]
NEAR = [0.05, -1.52, 1.52, -1.6, -1.52, 0.05]


def plan_of(**sections):
    data = {"targets": {"goal": {"joints": NEAR}}, "simulation": {"initial": START, "duration": 1.0}}
    for key, value in sections.items():
        data[key] = {**data.get(key, {}), **value} if isinstance(value, dict) and key in data else value
    return build_plan(validate(data, "test.yaml"))


def test_position_error_decays_like_exp_minus_t():
    """K_position = I, λ small, no saturation: ‖e_pos(t)‖ = ‖e_pos(0)‖·exp(−t) to 1%."""
    plan = plan_of(
        simulation={"duration": 3.0, "dt": 0.001},
        controller={"lambda": 1.0e-4},
        robot={"joint_velocity_limit": 100.0},
    )
    (c,), _ = run_arrays([plan])
    assert not c.saturated.any()
    t = c.t_ns / 1e9
    ratio = c.position_error_m / (c.position_error_m[0] * np.exp(-t))
    assert c.position_error_m[-1] < 0.06 * c.position_error_m[0]
    assert np.abs(ratio - 1).max() < 0.01


def test_orientation_error_decays_with_its_own_weight():
    """K_orientation = 0.5·I: θ(t) = θ(0)·exp(−t/2) to 1%, independent of the position task."""
    plan = plan_of(
        simulation={"duration": 3.0, "dt": 0.001},
        controller={"lambda": 1.0e-4},
        robot={"joint_velocity_limit": 100.0},
    )
    (c,), _ = run_arrays([plan])
    t = c.t_ns / 1e9
    ratio = c.orientation_error_rad / (c.orientation_error_rad[0] * np.exp(-0.5 * t))
    assert np.abs(ratio - 1).max() < 0.01


def test_times_are_integer_steps_and_events_fire_at_rounded_steps():
    """t_k = round(k·dt·1e9) ns, never accumulated; an event at `at` takes effect at step round(at/dt)."""
    plan = plan_of(
        simulation={"dt": 0.003, "duration": 0.9},
        schedule=[{"at": 0.0, "target": "goal"}, {"at": 0.31, "lambda": 0.2}],
    )
    (c,), _ = run_arrays([plan], chunk_steps=64)
    k = np.arange(300)
    assert np.array_equal(c.step, k)
    assert np.array_equal(c.t_ns, np.round(k * 0.003 * 1e9).astype(np.int64))
    switch = round(0.31 / 0.003)
    assert np.all(c.lam[:switch] == 0.05) and np.all(c.lam[switch:] == 0.2)


def test_velocity_limit_holds_and_saturation_is_flagged():
    """|qd_i| ≤ 0.7 rad/s on every joint at every step; saturated marks exactly the steps where qd ≠ u."""
    plan = build_plan(
        validate(
            {
                "targets": {"far": {"joints": [1.5, -1.0, 1.0, -2.0, -1.0, 1.0]}},
                "robot": {"joint_velocity_limit": 0.7},
            },
            "t.yaml",
        )
    )
    (c,), _ = run_arrays([plan])
    assert np.abs(c.qd).max() <= 0.7
    assert c.saturated.any() and not c.saturated.all()
    assert np.array_equal(c.saturated, np.any(c.qd != c.u, axis=1))


def _pose_of(q: list[float]) -> list[list[float]]:
    """The UR3e tool0 pose at q, as a matrix target."""
    return Kinematics(load_robot("ur3e")).pose(np.array(q)).tolist()


def test_integration_is_zero_order_hold_with_position_clamp():
    """q_{k+1} = clamp(q_k + dt·qd_k); clamped joints are counted and never leave their limits."""
    plan = plan_of(
        robot={
            "joint_position_limits": {"lower": [-0.02, -3, -3, -3, -3, -3], "upper": [0.02, 3, 3, 3, 3, 3]}
        },
        # A pose beyond joint 1's limits (a joints target there is refused as unreachable).
        targets={"goal": {"matrix": _pose_of([0.5, -1.52, 1.52, -1.6, -1.52, 0.05])}},
        simulation={"initial": [0, "-pi/2", "pi/2", "-pi/2", "-pi/2", 0], "duration": 1.0},
    )
    (c,), (final,) = run_arrays([plan])
    expected_next = np.clip(c.q[:-1] + plan.dt_s * c.qd[:-1], plan.q_lower, plan.q_upper)
    assert np.array_equal(c.q[1:], expected_next)
    assert np.all(np.abs(c.q[:, 0]) <= 0.02) and c.limit_hits.sum() > 0
    assert np.array_equal(final.q, np.clip(c.q[-1] + plan.dt_s * c.qd[-1], plan.q_lower, plan.q_upper))


def test_reset_drives_joints_to_reset_configuration():
    """While reset is on, u = 1 s⁻¹·(q_reset − q): unsaturated, ‖q‖ decays like exp(−t)."""
    plan = plan_of(
        simulation={"initial": [0.1, -0.1, 0.1, -0.1, 0.1, -0.1], "duration": 2.0},
        schedule=[{"at": 0.0, "reset": True}],
    )
    (c,), _ = run_arrays([plan])
    assert c.reset.all() and not c.fallback.any()
    assert np.allclose(c.u, -c.q, atol=1e-15)
    t = c.t_ns / 1e9
    norm = np.linalg.norm(c.q, axis=1)
    assert np.abs(norm / (norm[0] * np.exp(-t)) - 1).max() < 0.01


def test_singular_start_with_zero_lambda_stays_finite():
    """Starting at singular_2 with λ = 0, every command is finite and the fallbacks are counted."""
    plan = plan_of(
        singular={"singular_2": ["pi/3", 0, 0, "-pi/2", 0, 0]},
        simulation={"initial": "singular_2", "duration": 0.2},
        controller={"lambda": 0.0},
    )
    (c,), _ = run_arrays([plan])
    assert np.all(np.isfinite(c.u)) and np.all(np.isfinite(c.q))
    assert c.fallback[0] and c.fallback.sum() >= 1


def test_recorded_pose_and_error_match_kinematics():
    """Sample k's tool pose is FK(q_k) and e_pos its gap to the goal (raw, unweighted)."""
    plan = plan_of(controller={"weights": {"position": [3, 3, 3]}})
    (c,), _ = run_arrays([plan])
    kin = Kinematics(load_robot("ur3e"))
    for k in (0, 137, len(c) - 1):
        T = kin.pose(c.q[k])
        assert np.allclose(c.tool_xyzquat[k, :3], T[:3, 3], atol=1e-14)
        assert np.allclose(c.e_pos[k], plan.base_from_goal[0, :3, 3] - T[:3, 3], atol=1e-14)


def test_two_runs_are_bit_identical():
    """The same scenario twice gives identical arrays."""
    plan = plan_of(controller={"damping": {"adaptive": {"lambda_max": 0.1, "sigma_threshold": 0.05}}})
    (a,), _ = run_arrays([plan])
    (b,), _ = run_arrays(
        [plan_of(controller={"damping": {"adaptive": {"lambda_max": 0.1, "sigma_threshold": 0.05}}})]
    )
    for field in a.__dataclass_fields__:
        assert np.array_equal(getattr(a, field), getattr(b, field)), field


@pytest.mark.parametrize("chunk", [7, 1000])
def test_chunking_does_not_change_results(chunk):
    """Chunk size is a memory knob only: results equal those of one big chunk."""
    plan = plan_of()
    (a,), _ = run_arrays([plan], chunk_steps=chunk)
    (b,), _ = run_arrays([plan], chunk_steps=10_000)
    for field in a.__dataclass_fields__:
        assert np.array_equal(getattr(a, field), getattr(b, field)), field


def test_each_run_of_a_batch_equals_the_run_alone():
    """Seven runs stepped together (their monitoring split between two threads) give, run by run, the
    bits of each run stepped alone; finals included."""
    plans = [
        plan_of(
            controller={"lambda": lam, "velocity_limit": limit},
            simulation={"initial": START if i % 2 else [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]},
        )
        for i, (lam, limit) in enumerate(
            [
                (0.0, "clip"),
                (0.01, "scale"),
                (0.05, "clip"),
                (0.1, "scale"),
                (0.2, "clip"),
                (0.0, "scale"),
                (0.3, "clip"),
            ]
        )
    ]
    together, finals = run_arrays(plans, chunk_steps=64)
    for plan, a, final in zip(plans, together, finals, strict=True):
        (b,), (final_alone,) = run_arrays([plan], chunk_steps=64)
        for field in a.__dataclass_fields__:
            assert np.array_equal(getattr(a, field), getattr(b, field)), field
        assert np.array_equal(final.q, final_alone.q)
