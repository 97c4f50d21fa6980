"""The loop (simulate + stepper, a run alone and a batch) against the plain reference, tests/reference_law.py.

Each recorded sample k is recomputed from what the loop recorded at q_k (its J and tool pose, checked
against Pinocchio) with the reference's step: errors, command, limited command, q_{k+1} and the flags
must be the loop's bit for bit, on random states, gains, λ and limits.
"""

import numpy as np
import pinocchio as pin
import pytest
import reference_law as ref

from urvel.plan import build_plan
from urvel.scenario import validate
from urvel.simulate import run_arrays

STEPS = 4
DT_S = 0.002
_WXYZ = [6, 3, 4, 5]  # Pinocchio's x y z qx qy qz qw → w x y z


def pinocchio_pose_and_jacobian(plan, q) -> tuple[np.ndarray, np.ndarray]:
    """base_from_tool (4, 4) and the LOCAL_WORLD_ALIGNED Jacobian in base axes, by Pinocchio's own calls."""
    model = plan.robot.model
    data = model.createData()
    tool, base = model.getFrameId(plan.robot.tool_frame), plan.robot.base_frame_id
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    world_from_base = data.oMf[base]  # a URDF may place base_link below a world root
    R = world_from_base.rotation.T
    J_world = pin.getFrameJacobian(model, data, tool, pin.LOCAL_WORLD_ALIGNED)
    return world_from_base.actInv(data.oMf[tool]).homogeneous, np.vstack([R @ J_world[:3], R @ J_world[3:]])


def reference_steps(plan, c, n: int) -> ref.Step:
    """The reference's step at each of the first n samples of chunk c (constant goal, λ and weights)."""
    g = plan.initial_goal
    return ref.step(
        q=c.q[:n],
        t_c=c.tool_xyzquat[:n, :3],
        quat_c=c.tool_xyzquat[:n][:, _WXYZ],
        J=c.J[:n],
        t_d=plan.base_from_goal[g, :3, 3],
        quat_d=plan.goal_quat_wxyz[g],
        K_position=plan.K_position,
        K_orientation=plan.K_orientation,
        lam=plan.lam,
        v_max=plan.v_max_rad_s,
        scale=plan.scale_limit,
        dt_s=plan.dt_s,
        q_lower=plan.q_lower,
        q_upper=plan.q_upper,
    )


def random_scenario(rng, model):
    q0 = rng.uniform(-np.pi, np.pi, 6)
    A, B = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    return {
        "robot": {"model": model, "joint_velocity_limit": rng.uniform(0.05, 1.0, 6).tolist()},
        "simulation": {"dt": DT_S, "duration": STEPS * DT_S, "initial": q0.tolist()},
        "controller": {
            "lambda": float(rng.choice([0.02, 0.05, 0.3])),
            "weights": {"position": (A @ A.T + np.eye(3)).tolist(), "orientation": (B @ B.T).tolist()},
            "velocity_limit": str(rng.choice(["clip", "scale"])),
        },
        # A goal anywhere in the workspace, far from q0, so that limits and large rotations occur.
        "targets": {"goal": {"joints": rng.uniform(-np.pi, np.pi, 6).tolist()}},
    }


@pytest.mark.parametrize("model", ["ur5", "ur3e"])
@pytest.mark.parametrize("batch", [False, True], ids=["single", "batch"])
def test_loop_matches_the_reference_bit_for_bit(model, batch):
    """Every recorded sample of 12 random runs (chunks of 3 steps) is the reference's step from q_k, bit
    for bit; q_{k+1} too, and the last one is the final q; J and the pose are Pinocchio's at q_k."""
    rng = np.random.default_rng(7)
    plans = [build_plan(validate(random_scenario(rng, model), "fast.yaml")) for _ in range(12)]
    if batch:
        chunks, finals = run_arrays(plans, chunk_steps=3)
    else:
        alone = [run_arrays([p], chunk_steps=3) for p in plans]
        chunks, finals = [a[0][0] for a in alone], [a[1][0] for a in alone]
    saturated = 0
    for plan, c, final in zip(plans, chunks, finals, strict=True):
        for k in range(STEPS):
            T, J = pinocchio_pose_and_jacobian(plan, c.q[k])
            assert (
                np.abs(c.J[k] - J).max() <= 1e-12 and np.abs(c.tool_xyzquat[k, :3] - T[:3, 3]).max() <= 1e-12
            )
        want = reference_steps(plan, c, STEPS)
        for name in ("e_pos", "e_ori", "u", "qd", "saturated", "limit_hits", "fallback"):
            assert np.array_equal(getattr(c, name), getattr(want, name)), (model, name)
        assert np.array_equal(c.q[1:], want.q_next[:-1]) and np.array_equal(final.q, want.q_next[-1])
        saturated += int(c.saturated.sum())
    assert saturated > 0  # the limits were exercised, not only the unsaturated path


def test_fallback_steps_take_the_svd_pseudoinverse():
    """λ = 0 from singular_2: the loop falls back where the reference's exact rule does, there commands
    pinv(J)·e bit for bit, and elsewhere the reference's command to 1e-9."""
    data = {
        "simulation": {"dt": DT_S, "duration": 20 * DT_S, "initial": ["pi/3", 0, 0, "-pi/2", 0, 0]},
        "controller": {"lambda": 0.0, "weights": {"orientation": [1, 1, 1]}},
        "robot": {"model": "ur3e", "joint_velocity_limit": 100.0},
        "targets": {"goal": {"joints": [0.9, -0.4, 0.5, -1.2, 0.3, 0.2]}},
    }
    plan = build_plan(validate(data, "fallback.yaml"))
    (c,), _ = run_arrays([plan])
    want = reference_steps(plan, c, len(c))
    assert c.fallback[0] and not c.fallback.all()
    assert np.array_equal(c.fallback, want.fallback)
    assert np.array_equal(c.u[c.fallback], want.u[c.fallback])
    gap = np.abs(c.u - want.u).max(axis=1)
    assert np.all(gap <= 1e-9 * np.maximum(1.0, np.abs(want.u).max(axis=1)))


@pytest.mark.parametrize("model", ["ur3e", "ur5", "ur10e", "ur30"])
def test_monitoring_matches_the_reference_at_singular_and_random_configurations(model):
    """The compiled monitoring (through a run) against the reference's LAPACK definitions: σ to
    1e-12·σ_max at the exercise's two singular configurations and at random ones, the zero σ of a
    singularity below 1e-12, and w_orientation within its bound (nv/3)^(3/2), the top of the viewer's
    fixed axis."""
    rng = np.random.default_rng(3)
    configurations = [[0, -np.pi / 2, 0, -np.pi / 2, 0, 0], [np.pi / 3, 0, 0, -np.pi / 2, 0, 0]]
    configurations += rng.uniform(-np.pi, np.pi, (30, 6)).tolist()
    for q0 in configurations:
        data = random_scenario(rng, model)
        data["simulation"].update(initial=q0, duration=DT_S)
        plan = build_plan(validate(data, "monitor.yaml"))
        (c,), _ = run_arrays([plan])
        want = ref.manipulability(c.J[0])
        assert np.abs(c.sigma[0] - want.sigma).max() <= 1e-12 * want.sigma[0]
        assert np.all(c.sigma[0][want.sigma < 1e-12 * want.sigma[0]] < 1e-12)
        assert c.w_orientation[0] <= (plan.nv / 3) ** 1.5
