"""The fixed-step closed loop of SPEC §2, for one run or many runs stepped together.

Runs that share a robot and a step count advance in lockstep as one batch: one Pinocchio call per run,
then one numpy call per stage of the control law for the whole batch. A single run is a batch of one.
Nothing here does I/O or reads the clock; the loop yields Chunks of samples and nothing else.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterator

import numpy as np

from urvel import control
from urvel.kinematics import Kinematics
from urvel.plan import Plan
from urvel.streams import Chunk, Final

CHUNK_STEPS = 1000
_WXYZ = [6, 3, 4, 5]  # Pinocchio's XYZQUAT is x y z qx qy qz qw


def t_ns(step: np.ndarray | int, dt_s: float) -> np.ndarray:
    """Sample times in integer nanoseconds, from the step index (never an accumulated t += dt)."""
    return np.round(np.asarray(step, dtype=np.float64) * dt_s * 1e9).astype(np.int64)


class Simulation:
    """Iterate to get, per chunk, one Chunk per plan; then ``final`` holds each run's q_N and errors."""

    def __init__(self, plans: list[Plan], chunk_steps: int = CHUNK_STEPS):
        if not plans:
            raise ValueError("nothing to simulate")
        first = plans[0]
        for p in plans:
            if p.robot.model is not first.robot.model or p.n_steps != first.n_steps:
                raise ValueError("runs stepped together must share the robot model and the step count")
        self.plans = plans
        self.chunk_steps = chunk_steps
        self.final: list[Final] = []
        self.steps_done = 0

    def __iter__(self) -> Iterator[list[Chunk]]:
        plans = self.plans
        B, nv, N = len(plans), plans[0].nv, plans[0].n_steps
        kins = [Kinematics(p.robot) for p in plans]
        stack = np.stack

        # Per-run constants, stacked on the batch axis.
        dt = np.array([p.dt_s for p in plans])[:, None]
        v_max = stack([p.v_max_rad_s for p in plans])
        q_lo, q_hi = stack([p.q_lower for p in plans]), stack([p.q_upper for p in plans])
        q_reset = stack([p.q_reset for p in plans])
        gain = np.array([p.reset_gain_per_s for p in plans])[:, None]
        scale = np.array([p.scale_limit for p in plans])
        adaptive = np.array([p.adaptive is not None for p in plans])
        lam_max = np.array([p.adaptive[0] if p.adaptive else 0.0 for p in plans])
        eps = np.array([p.adaptive[1] if p.adaptive else 1.0 for p in plans])

        # Per-run state that the schedule switches.
        q = stack([p.q0 for p in plans]).astype(float)
        lam = np.array([p.lam for p in plans])
        K_p, K_o = stack([p.K_position for p in plans]), stack([p.K_orientation for p in plans])
        goal = np.array([p.initial_goal for p in plans], dtype=np.int32)
        reset = np.zeros(B, dtype=bool)
        goal_xyz = stack([p.base_from_goal[g, :3, 3] for p, g in zip(plans, goal, strict=True)])
        goal_quat = stack([p.goal_quat_wxyz[g] for p, g in zip(plans, goal, strict=True)])

        events: dict[int, list[tuple[int, object]]] = defaultdict(list)
        for i, p in enumerate(plans):
            for ev in p.events:
                events[ev.step].append((i, ev))
        any_adaptive, any_scale = adaptive.any(), scale.any()

        for k0 in range(0, N, self.chunk_steps):
            n = min(self.chunk_steps, N - k0)
            J_all = np.empty((B, n, 6, nv))
            X_all = np.empty((B, n, 7))
            rec = {
                name: np.empty((B, n) + shape, dtype=dtype)
                for name, shape, dtype in (
                    ("q", (nv,), float), ("qd", (nv,), float), ("u", (nv,), float),
                    ("e_pos", (3,), float), ("e_ori", (3,), float), ("goal", (), np.int32), ("lam", (), float),
                    ("saturated", (), bool), ("reset", (), bool), ("fallback", (), bool), ("limit_hits", (), np.int8),
                )
            }  # fmt: skip
            for j in range(n):
                k = k0 + j
                for i, ev in events.get(k, ()):
                    if ev.goal is not None:
                        goal[i] = ev.goal
                        goal_xyz[i] = plans[i].base_from_goal[ev.goal, :3, 3]
                        goal_quat[i] = plans[i].goal_quat_wxyz[ev.goal]
                    if ev.lam is not None:
                        lam[i] = ev.lam
                    if ev.K_position is not None:
                        K_p[i], K_o[i] = ev.K_position, ev.K_orientation
                    if ev.reset is not None:
                        reset[i] = ev.reset
                for i in range(B):
                    kins[i].update(q[i], J_all[i, j], X_all[i, j])
                J, X = J_all[:, j], X_all[:, j]

                e_pos = goal_xyz - X[:, :3]
                e_ori = control.orientation_error(goal_quat, X[:, _WXYZ])
                lam_k = lam
                if any_adaptive:
                    sigma_min = np.linalg.svd(J, compute_uv=False)[:, -1]
                    lam_k = np.where(adaptive, control.adaptive_lambda(sigma_min, lam_max, eps), lam)
                e = control.weighted_error(e_pos, e_ori, K_p, K_o)
                u, fallback = control.dls(J, e, lam_k)
                if reset.any():
                    u = np.where(reset[:, None], gain * (q_reset - q), u)
                    fallback = fallback & ~reset
                qd, saturated = control.limit_clip(u, v_max)
                if any_scale:
                    qd_s, sat_s = control.limit_scale(u, v_max)
                    qd, saturated = np.where(scale[:, None], qd_s, qd), np.where(scale, sat_s, saturated)

                q_next = q + dt * qd
                q_clamped = np.clip(q_next, q_lo, q_hi)
                r = rec
                r["q"][:, j], r["qd"][:, j], r["u"][:, j] = q, qd, u
                r["e_pos"][:, j], r["e_ori"][:, j] = e_pos, e_ori
                r["goal"][:, j], r["lam"][:, j], r["reset"][:, j] = goal, lam_k, reset
                r["saturated"][:, j], r["fallback"][:, j] = saturated, fallback
                r["limit_hits"][:, j] = np.count_nonzero(q_clamped != q_next, axis=-1)
                q = q_clamped

            m = control.manipulability(J_all)
            steps = np.arange(k0, k0 + n, dtype=np.int64)
            self.steps_done = k0 + n
            yield [
                Chunk(
                    step=steps,
                    t_ns=t_ns(steps, plans[i].dt_s),
                    **{name: a[i] for name, a in rec.items()},
                    tool_xyzquat=X_all[i],
                    J=J_all[i],
                    sigma=m.sigma[i],
                    w=m.w[i],
                    w_position=m.w_position[i],
                    w_orientation=m.w_orientation[i],
                    kappa=m.kappa[i],
                )
                for i in range(B)
            ]

        self.final = [self._final(kins[i], plans[i], q[i], int(goal[i])) for i in range(B)]

    def _final(self, kin: Kinematics, plan: Plan, q: np.ndarray, goal: int) -> Final:
        J, X = np.empty((6, plan.nv)), np.empty(7)
        kin.update(q, J, X)
        e_pos = plan.base_from_goal[goal, :3, 3] - X[:3]
        e_ori = control.orientation_error(plan.goal_quat_wxyz[goal], X[_WXYZ])
        return Final(plan.n_steps, q.copy(), X, e_pos, e_ori, goal)


def run_arrays(plans: list[Plan], chunk_steps: int = CHUNK_STEPS) -> tuple[list[Chunk], list[Final]]:
    """Simulate to the end and return each run's whole stream (for tests and small studies)."""
    from urvel.streams import concat

    sim = Simulation(plans, chunk_steps)
    per_run: list[list[Chunk]] = [[] for _ in plans]
    for chunks in sim:
        for acc, c in zip(per_run, chunks, strict=True):
            acc.append(c)
    return [concat(c) for c in per_run], sim.final


def group(plans: list[Plan]) -> list[list[int]]:
    """Indices of plans that can step together: the same robot model and step count."""
    groups: dict[tuple[int, int], list[int]] = defaultdict(list)
    for i, p in enumerate(plans):
        groups[(id(p.robot.model), p.n_steps)].append(i)
    return list(groups.values())
