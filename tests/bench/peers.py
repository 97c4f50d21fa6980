"""Peers on the same task: what one closed-loop control step costs in other people's code.

The task is the exercise 5.4 scenario's loop (configs/exercise_5_4.yaml): a UR3e (or the peer's nearest
UR), dt = 0.002 s, from the config's initial q0 towards target_1. Each step: forward kinematics and the
6×6 world-aligned Jacobian at tool0, e = [p_d − p; quaternion error] (docs/control-law.md, shortest path, K = I),
u = Jᵀ(JJᵀ + 2λ²I)⁻¹e with λ = 0.05, clip to ±0.7 rad/s, q += dt·qd.

- ``naive``: numpy + Pinocchio the way a student writes it (np.linalg.inv, concatenate, per-step arrays).
- ``roboticstoolbox``: Peter Corke's toolbox, ``fkine`` and ``jacob0`` of its DH UR3 (it has no UR3e).
- ``pink``: Stéphane Caron's differential IK, a ``FrameTask`` solved as a QP each step.

Each peer first runs CONVERGE_STEPS steps and reports the final position error, so the timings are of
a loop that works; then REPEATS timed runs of STEPS steps from q0, and the median µs per step.
A peer that cannot run says why (status "unavailable"); no number is ever made up.

Run alone: .venv/bin/python tests/bench/peers.py
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

CONFIG = Path(__file__).resolve().parents[2] / "configs" / "exercise_5_4.yaml"
TARGET = "target_1"
DT = 0.002  # [s]
LAM = 0.05  # damping λ
V_MAX = 0.7  # [rad/s] the exercise's safety limit
STEPS = 2000
REPEATS = 5
CONVERGE_STEPS = 5000
TOL_M = 1e-3
INSTALL_HINT = "not installed: pip install '.[bench]'"


def _exercise() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q0, target_1's joints and its 4×4 pose (urvel's UR3e) from the exercise's config."""
    from urvel.plan import build_plan
    from urvel.scenario import load

    scenario, _ = load(CONFIG)
    plan = build_plan(scenario, str(CONFIG), CONFIG.parent)
    g = plan.goal_names.index(TARGET)
    return plan.q0.copy(), plan.goal_joints[g].copy(), plan.base_from_goal[g].copy()


def quat_error(w_d: float, v_d: np.ndarray, w: float, v: np.ndarray) -> np.ndarray:
    """The orientation error of docs/control-law.md from the desired [w_d, v_d] and current [w, v] unit quaternions."""
    v_c = -v  # conjugate of the current rotation
    w_e = w_d * w - v_d @ v_c
    v_e = w_d * v_c + w * v_d + np.cross(v_d, v_c)
    if w_e < 0:
        w_e, v_e = -w_e, -v_e
    nv = np.linalg.norm(v_e)
    theta = 2 * np.arctan2(nv, w_e)
    return np.zeros(3) if theta < 1e-10 else theta * v_e / nv


def _unavailable(name: str, reason: str) -> dict:
    return {"name": name, "status": "unavailable", "reason": reason.strip().splitlines()[0]}


def _measure(name: str, run: Callable[[int], float], **info) -> dict:
    """run(n) does n steps from q0 and returns the final position error [m]."""
    try:
        final = run(CONVERGE_STEPS)  # also the warm-up
        times = []
        for _ in range(REPEATS):
            t0 = time.perf_counter()
            run(STEPS)
            times.append(time.perf_counter() - t0)
    except Exception as exc:  # a peer's own failure, reported rather than raised
        return _unavailable(name, f"{type(exc).__name__}: {exc}")
    result = {
        "name": name,
        **info,
        "us_per_step": statistics.median(times) / STEPS * 1e6,
        "steps": STEPS,
        "repeats": REPEATS,
        "final_error_m": float(final),
        "status": "ok" if final < TOL_M else "failed",
    }
    if final >= TOL_M:
        result["reason"] = f"did not converge: {final:.3g} m after {CONVERGE_STEPS} steps"
    return result


def naive() -> dict:
    """numpy + Pinocchio, written plainly, on urvel's UR3e model."""
    try:
        import pinocchio as pin

        from urvel.robots import load_robot
    except ImportError:
        return _unavailable("naive", INSTALL_HINT)
    q0, _, T_d = _exercise()
    model = load_robot("ur3e").model
    data = model.createData()
    tool = model.getFrameId("tool0")
    p_d = T_d[:3, 3]
    quat_d = pin.Quaternion(T_d[:3, :3])
    w_d, v_d = quat_d.w, quat_d.vec()

    def run(n: int) -> float:
        q = q0.copy()
        for _ in range(n):
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            J = pin.getFrameJacobian(model, data, tool, pin.LOCAL_WORLD_ALIGNED)
            pose = data.oMf[tool]
            quat = pin.Quaternion(pose.rotation)
            e = np.concatenate([p_d - pose.translation, quat_error(w_d, v_d, quat.w, quat.vec())])
            u = J.T @ np.linalg.inv(J @ J.T + 2 * LAM**2 * np.eye(6)) @ e
            q = q + DT * np.clip(u, -V_MAX, V_MAX)
        pin.framesForwardKinematics(model, data, q)
        return float(np.linalg.norm(p_d - data.oMf[tool].translation))

    return _measure("naive", run, model="urvel ur3e (pinocchio)")


def roboticstoolbox() -> dict:
    """roboticstoolbox-python: fkine + jacob0 of its DH UR3, the same law around them in numpy."""
    try:
        import roboticstoolbox as rtb
        from spatialmath.base import r2q
    except ImportError:
        return _unavailable("roboticstoolbox", INSTALL_HINT)
    q0, q_goal, _ = _exercise()
    robot = rtb.models.DH.UR3()
    T_d = robot.fkine(q_goal).A  # the goal from the peer's own kinematics
    p_d = T_d[:3, 3]
    quat_d = r2q(T_d[:3, :3])  # [w, x, y, z]

    def run(n: int) -> float:
        q = q0.copy()
        for _ in range(n):
            T = robot.fkine(q).A
            J = robot.jacob0(q)  # [v; ω] in base axes at the end effector
            quat = r2q(T[:3, :3])
            e = np.concatenate([p_d - T[:3, 3], quat_error(quat_d[0], quat_d[1:], quat[0], quat[1:])])
            u = J.T @ np.linalg.inv(J @ J.T + 2 * LAM**2 * np.eye(6)) @ e
            q = q + DT * np.clip(u, -V_MAX, V_MAX)
        return float(np.linalg.norm(p_d - robot.fkine(q).A[:3, 3]))

    return _measure("roboticstoolbox", run, model="rtb.models.DH.UR3")


def pink() -> dict:
    """pin-pink: FrameTask on tool0 (costs 1) solved as a QP per step, on urvel's UR3e model.

    The nearest equivalent of the law: task gain α = dt (K = I: Δq/dt solves J v = e), Tikhonov
    damping 2λ² (so the unconstrained QP is the same DLS), a ±0.7 rad/s box limit instead of the clip.
    Pink's error is the body-frame log6 of the pose error, not urvel's quaternion error.
    """
    try:
        import pinocchio as pin
        import qpsolvers
        from pink import Configuration, solve_ik
        from pink.limits import VelocityLimit
        from pink.tasks import FrameTask

        from urvel.robots import load_robot
    except ImportError:
        return _unavailable("pink", INSTALL_HINT)
    solvers = qpsolvers.available_solvers
    if not solvers:
        return _unavailable("pink", "no QP solver installed: pip install quadprog")
    solver = "quadprog" if "quadprog" in solvers else solvers[0]
    q0, _, T_d = _exercise()
    model = pin.Model(load_robot("ur3e").model)  # a copy: pink attaches attributes to its model
    data = model.createData()
    task = FrameTask("tool0", position_cost=1.0, orientation_cost=1.0, gain=DT)
    task.set_target(pin.SE3(T_d[:3, :3], T_d[:3, 3]))
    limits = [VelocityLimit(model, np.full(model.nv, V_MAX))]

    def run(n: int) -> float:
        conf = Configuration(model, data, q0)
        for _ in range(n):
            v = solve_ik(conf, [task], DT, solver=solver, damping=2 * LAM**2, limits=limits)
            conf.integrate_inplace(v, DT)
        return float(np.linalg.norm(T_d[:3, 3] - conf.get_transform_frame_to_world("tool0").translation))

    return _measure("pink", run, model="urvel ur3e (pinocchio)", solver=solver)


PEERS = (naive, roboticstoolbox, pink)


def run_all() -> list[dict]:
    return [peer() for peer in PEERS]


if __name__ == "__main__":
    for result in run_all():
        print(result)
