"""The optimized loop (simulate.py's single-run and batch steppers) against a plain reference of SPEC §1.

The reference is written the way the spec reads: Pinocchio for pose and Jacobian, pin.Quaternion products
for the orientation error, np.linalg.inv for the damped pseudoinverse, np.clip and a min for the limits.
Both steppers must agree with it to 1e-12 on random states, gains, dampings and limits.
"""

import numpy as np
import pinocchio as pin
import pytest

from urvel.plan import build_plan
from urvel.scenario import validate
from urvel.simulate import run_arrays

STEPS = 4
DT_S = 0.002


def reference_step(plan, q, goal, lam, K_p, K_o, v_max, scale):
    """One step of SPEC §1 from q: returns e_pos, e_ori, u, qd, q_next, σ, [w, w_position, w_orientation]."""
    model = plan.robot.model
    data = model.createData()
    tool, base = model.getFrameId(plan.robot.tool_frame), plan.robot.base_frame_id
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    # Poses and Jacobian axes are base_link's, which a URDF may place below a world root.
    world_from_base = data.oMf[base]
    current = world_from_base.actInv(data.oMf[tool])
    R = world_from_base.rotation.T
    J_world = pin.getFrameJacobian(model, data, tool, pin.LOCAL_WORLD_ALIGNED)
    J = np.vstack([R @ J_world[:3], R @ J_world[3:]])
    desired = pin.SE3(plan.base_from_goal[goal])
    e_pos = desired.translation - current.translation

    q_e = pin.Quaternion(desired.rotation) * pin.Quaternion(current.rotation).conjugate()
    w_e, v_e = q_e.w, q_e.vec()
    if w_e < 0:
        w_e, v_e = -w_e, -v_e
    nv = np.linalg.norm(v_e)
    theta = 2 * np.arctan2(nv, w_e)
    e_ori = np.zeros(3) if theta < 1e-10 else theta * v_e / nv

    e = np.concatenate([K_p @ e_pos, K_o @ e_ori])
    u = J.T @ np.linalg.inv(J @ J.T + 2 * lam**2 * np.eye(6)) @ e
    if scale:
        qd = min(1.0, np.min(v_max / np.abs(u))) * u
    else:
        qd = np.clip(u, -v_max, v_max)
    q_next = np.clip(q + DT_S * qd, plan.q_lower, plan.q_upper)
    gauges = [np.sqrt(np.linalg.det(M @ M.T)) for M in (J, J[:3], J[3:])]
    return e_pos, e_ori, u, qd, q_next, np.linalg.svd(J, compute_uv=False), np.array(gauges)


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
def test_fast_path_matches_plain_reference(model, batch):
    rng = np.random.default_rng(7)
    plans = [build_plan(validate(random_scenario(rng, model), "fast.yaml")) for _ in range(12)]
    if batch:
        chunks, _ = run_arrays(plans, chunk_steps=3)
    else:
        chunks = [run_arrays([p], chunk_steps=3)[0][0] for p in plans]
    saturated = 0
    for plan, c in zip(plans, chunks, strict=True):
        K_p, K_o = plan.K_position, plan.K_orientation
        for k in range(STEPS):
            ref = reference_step(
                plan, c.q[k], plan.initial_goal, plan.lam, K_p, K_o, plan.v_max_rad_s, plan.scale_limit
            )
            q_next = c.q[k + 1] if k + 1 < STEPS else None
            gauges = np.array([c.w[k], c.w_position[k], c.w_orientation[k]])
            got = (c.e_pos[k], c.e_ori[k], c.u[k], c.qd[k], q_next, c.sigma[k], gauges)
            names = ("e_pos", "e_ori", "u", "qd", "q_next", "sigma", "w")
            for name, a, b in zip(names, got, ref, strict=True):
                if a is None:
                    continue
                scale = max(1.0, float(np.abs(b).max()))
                assert np.abs(a - b).max() <= 1e-12 * scale, (model, k, name, a, b)
            assert c.kappa[k] == pytest.approx(ref[5][0] / ref[5][-1], rel=1e-9)
            saturated += bool(c.saturated[k])
    assert saturated > 0  # the limits were exercised, not only the unsaturated path


def test_fallback_steps_take_the_svd_pseudoinverse():
    """λ = 0 from singular_2: the steps flagged as fallbacks command pinv(J)·e; the others solve J u = e."""
    data = {
        "simulation": {"dt": DT_S, "duration": 20 * DT_S, "initial": ["pi/3", 0, 0, "-pi/2", 0, 0]},
        "controller": {"lambda": 0.0, "weights": {"orientation": [1, 1, 1]}},
        "robot": {"model": "ur3e", "joint_velocity_limit": 100.0},
        "targets": {"goal": {"joints": [0.9, -0.4, 0.5, -1.2, 0.3, 0.2]}},
    }
    plan = build_plan(validate(data, "fallback.yaml"))
    (c,), _ = run_arrays([plan])
    assert c.fallback[0] and not c.fallback.all()
    for k in range(len(c)):
        e = np.concatenate([c.e_pos[k], c.e_ori[k]])
        if c.fallback[k]:
            expected = np.linalg.pinv(c.J[k], rcond=1e-12) @ e
            assert np.abs(c.u[k] - expected).max() <= 1e-9 * max(1.0, np.abs(expected).max())
        else:
            assert np.abs(c.J[k] @ c.u[k] - e).max() <= 1e-6 * max(1.0, np.abs(e).max())


@pytest.mark.parametrize("model", ["ur3e", "ur5", "ur10e", "ur30"])
def test_monitoring_matches_numpy_at_singular_and_random_configurations(model):
    """kernel.monitor (through a run) against control.manipulability (LAPACK): σ to 1e-12·σ_max at the
    exercise's two singular configurations and at random ones, the zero σ of a singularity below
    1e-12, and w_orientation within its bound (nv/3)^(3/2), the top of the viewer's fixed axis."""
    from urvel import control

    rng = np.random.default_rng(3)
    configurations = [[0, -np.pi / 2, 0, -np.pi / 2, 0, 0], [np.pi / 3, 0, 0, -np.pi / 2, 0, 0]]
    configurations += rng.uniform(-np.pi, np.pi, (30, 6)).tolist()
    for q0 in configurations:
        data = random_scenario(rng, model)
        data["simulation"].update(initial=q0, duration=DT_S)
        plan = build_plan(validate(data, "monitor.yaml"))
        (c,), _ = run_arrays([plan])
        ref = control.manipulability(c.J[0])
        assert np.abs(c.sigma[0] - ref.sigma).max() <= 1e-12 * ref.sigma[0]
        assert np.all(c.sigma[0][ref.sigma < 1e-12 * ref.sigma[0]] < 1e-12)
        assert c.w_orientation[0] <= (plan.nv / 3) ** 1.5
