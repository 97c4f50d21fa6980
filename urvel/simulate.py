"""The fixed-step closed loop of SPEC §2, for one run or many runs stepped together.

Runs that share a robot and a step count advance in lockstep as one batch: one Pinocchio call per run,
then one numpy call per stage of the control law for the whole batch (``_Batch``). A run stepped alone
takes ``_Single``, the same law on Python floats around the same per-matrix LAPACK calls: numpy's cost
per call (about 0.5 µs) is what dominates a batch of one. The two give the same bits (see control.py).

Only what feeds the next step is computed inside the loop. What is read off the samples afterwards (the
saturation flags, the position-limit hits and the monitoring quantities σ, w, κ) is computed once per
chunk, batched over its steps, by ``_finish``, for both steppers.
Nothing here does I/O or reads the clock; the loop yields Chunks of samples and nothing else.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from urvel import control
from urvel.kinematics import Kinematics
from urvel.plan import Event, Plan
from urvel.streams import Chunk, Final

CHUNK_STEPS = 1000
_WXYZ = [6, 3, 4, 5]  # Pinocchio's XYZQUAT is x y z qx qy qz qw


def t_ns(step: np.ndarray | int, dt_s: float) -> np.ndarray:
    """Sample times in integer nanoseconds, from the step index (never an accumulated t += dt)."""
    return np.round(np.asarray(step, dtype=np.float64) * dt_s * 1e9).astype(np.int64)


@dataclass
class _Raw:
    """What the loop itself produces for one chunk of B runs × n steps; ``_finish`` derives the rest."""

    q: np.ndarray  # (B, n, nv)
    qd: np.ndarray  # (B, n, nv)
    u: np.ndarray  # (B, n, nv)
    e_pos: np.ndarray  # (B, n, 3)
    e_ori: np.ndarray  # (B, n, 3)
    X: np.ndarray  # (B, n, 7)
    J: np.ndarray  # (B, n, 6, nv)
    goal: np.ndarray  # (B, n) int32
    lam: np.ndarray  # (B, n)
    reset: np.ndarray  # (B, n) bool
    fallback: np.ndarray  # (B, n) bool
    q_end: np.ndarray  # (B, nv): q after the chunk's last step


def _events_by_step(plans: list[Plan]) -> dict[int, list[tuple[int, Event]]]:
    events: dict[int, list[tuple[int, Event]]] = defaultdict(list)
    for i, p in enumerate(plans):
        for ev in p.events:
            events[ev.step].append((i, ev))
    return dict(events)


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
        N = plans[0].n_steps
        stepper = _Single(plans[0]) if len(plans) == 1 else _Batch(plans)
        for k0 in range(0, N, self.chunk_steps):
            n = min(self.chunk_steps, N - k0)
            raw = stepper.run(k0, n)
            self.steps_done = k0 + n
            yield _finish(plans, raw, k0)
        self.final = [
            self._final(p, q, g) for p, q, g in zip(plans, stepper.q_now(), stepper.goal_now(), strict=True)
        ]

    def _final(self, plan: Plan, q: np.ndarray, goal: int) -> Final:
        kin = Kinematics(plan.robot)
        J, X = np.empty((6, plan.nv)), np.empty(7)
        kin.update(q, J, X)
        e_pos = plan.base_from_goal[goal, :3, 3] - X[:3]
        e_ori = control.orientation_error(plan.goal_quat_wxyz[goal], X[_WXYZ])
        return Final(plan.n_steps, q.copy(), X, e_pos, e_ori, goal)


def _finish(plans: list[Plan], r: _Raw, k0: int) -> list[Chunk]:
    """The Chunks of one stepped chunk: flags and monitoring quantities, batched over runs and steps."""
    B, n = r.q.shape[:2]
    dt = np.array([p.dt_s for p in plans])[:, None, None]
    # The loop stored q_{k+1} = clamp(q_k + dt·qd_k); the same elementwise operations give the unclamped
    # value, so a joint was clamped exactly where the two differ.
    q_next = np.concatenate([r.q[:, 1:], r.q_end[:, None]], axis=1)
    limit_hits = np.count_nonzero(q_next != r.q + dt * r.qd, axis=-1).astype(np.int8)
    saturated = np.empty((B, n), dtype=bool)
    for i, p in enumerate(plans):
        if p.scale_limit:
            saturated[i] = control.scale_factor(r.u[i], p.v_max_rad_s) < 1.0
        else:
            saturated[i] = np.any(r.qd[i] != r.u[i], axis=-1)
    m = control.manipulability(r.J)
    steps = np.arange(k0, k0 + n, dtype=np.int64)
    return [
        Chunk(
            step=steps,
            t_ns=t_ns(steps, p.dt_s),
            q=r.q[i],
            qd=r.qd[i],
            u=r.u[i],
            e_pos=r.e_pos[i],
            e_ori=r.e_ori[i],
            tool_xyzquat=r.X[i],
            goal=r.goal[i],
            lam=r.lam[i],
            saturated=saturated[i],
            reset=r.reset[i],
            fallback=r.fallback[i],
            limit_hits=limit_hits[i],
            J=r.J[i],
            sigma=m.sigma[i],
            w=m.w[i],
            w_position=m.w_position[i],
            w_orientation=m.w_orientation[i],
            kappa=m.kappa[i],
        )
        for i, p in enumerate(plans)
    ]


class _Single:
    """One run, stepped on Python floats; the 6×6 algebra stays in numpy (one LAPACK call per step).

    Every operation mirrors ``_Batch`` (through the ``*_scalar`` functions of control.py), in the same
    order, so a run gives the same bits here as inside a batch.
    """

    def __init__(self, plan: Plan):
        p = self.plan = plan
        kin = Kinematics(p.robot)
        self.update = kin.updater()
        self.frob2_bound = kin.jacobian_frobenius_bound()
        self.events = {step: [ev for _, ev in evs] for step, evs in _events_by_step([p]).items()}
        self.q = [float(x) for x in p.q0]
        self.reset = False
        self.K_p = tuple(p.K_position.ravel().tolist())
        self.K_o = tuple(p.K_orientation.ravel().tolist())
        self._set_goal(p.initial_goal)
        self._set_lambda(p.lam)

    def _set_goal(self, g: int) -> None:
        self.goal = g
        self.goal_xyz = tuple(self.plan.base_from_goal[g, :3, 3].tolist())
        self.goal_wxyz = tuple(self.plan.goal_quat_wxyz[g].tolist())

    def _set_lambda(self, lam: float) -> None:
        self.lam = float(lam)
        damping = 2.0 * (self.lam * self.lam)  # as control.dls
        self.D = damping * control.eye(6)  # as control.damped_gram adds it
        self.check = bool(control.needs_fallback_check(damping, self.frob2_bound))

    def _apply(self, ev: Event) -> None:
        if ev.goal is not None:
            self._set_goal(ev.goal)
        if ev.lam is not None:
            self._set_lambda(ev.lam)
        if ev.K_position is not None:
            self.K_p = tuple(ev.K_position.ravel().tolist())
            self.K_o = tuple(ev.K_orientation.ravel().tolist())
        if ev.reset is not None:
            self.reset = bool(ev.reset)

    def q_now(self) -> list[np.ndarray]:
        return [np.array(self.q)]

    def goal_now(self) -> list[int]:
        return [self.goal]

    def run(self, k0: int, n: int) -> _Raw:
        p = self.plan
        nv = p.nv
        J_buf = np.empty((n, 6, nv))
        goal_buf, lam_buf = np.full(n, self.goal, dtype=np.int32), np.full(n, self.lam)
        reset_buf, fallback_buf = np.full(n, self.reset), np.zeros(n, dtype=bool)
        rows: list[tuple[float, ...]] = []  # q, qd, u, e_pos, e_ori, tool pose of each step, as floats

        # Bind everything the loop touches to locals: attribute and global look-ups cost in Python.
        update, events = self.update, self.events
        matmul, add, solve1 = np.matmul, np.add, control.solve1
        orientation_error = control.orientation_error_scalar
        weighted_error = control.weighted_error_scalar
        scale_limit = p.scale_limit
        v_hi, q_lo, q_hi = p.v_max_rad_s.tolist(), p.q_lower.tolist(), p.q_upper.tolist()
        v_lo = [-v for v in v_hi]
        q_reset, gain, dt = p.q_reset.tolist(), float(p.reset_gain_per_s), float(p.dt_s)
        adaptive = p.adaptive
        lam_max, eps = adaptive if adaptive is not None else (0.0, 1.0)
        svd, frob2_bound = np.linalg.svd, self.frob2_bound
        q = self.q
        q_arr = np.array(q)
        gx, gy, gz = self.goal_xyz
        gw, gqx, gqy, gqz = self.goal_wxyz
        K_p, K_o, D, check, reset, lam = self.K_p, self.K_o, self.D, self.check, self.reset, self.lam

        for j in range(n):
            if k0 + j in events:
                for ev in events[k0 + j]:
                    self._apply(ev)
                gx, gy, gz = self.goal_xyz
                gw, gqx, gqy, gqz = self.goal_wxyz
                K_p, K_o, D, check, reset, lam = self.K_p, self.K_o, self.D, self.check, self.reset, self.lam
                goal_buf[j:], lam_buf[j:], reset_buf[j:] = self.goal, lam, reset

            J, X = update(q_arr)
            J_buf[j] = J
            Jc = J_buf[j]  # the C-ordered copy, as the batch sees it
            x, y, z, qx, qy, qz, qw = pose = X.tolist()
            e_pos = (gx - x, gy - y, gz - z)
            e_ori = orientation_error(gw, gqx, gqy, gqz, qw, qx, qy, qz)
            lam_k, D_k, check_k = lam, D, check
            if adaptive is not None:
                sigma_min = float(svd(Jc, compute_uv=False)[-1])
                lam_k = control.adaptive_lambda_scalar(sigma_min, lam_max, eps)
                damping = 2.0 * (lam_k * lam_k)
                D_k = damping * control.eye(6)
                check_k = bool(control.needs_fallback_check(damping, frob2_bound))
                lam_buf[j] = lam_k
            if reset:
                u = [gain * (r - a) for r, a in zip(q_reset, q, strict=True)]
            else:
                e = weighted_error(e_pos, e_ori, K_p, K_o)
                if check_k:  # λ small enough that J Jᵀ + 2λ²I may be singular: the full DLS
                    res = control.dls(Jc[None], np.array(e)[None], lam_k)
                    u = res.u[0].tolist()
                    fallback_buf[j] = res.fallback[0]
                else:  # control.dls without the fallback test, which cannot trigger
                    A = matmul(Jc, Jc.T)
                    add(A, D_k, out=A)
                    u = matmul(Jc.T, solve1(A, e)).tolist()  # = control.solve_dls(Jc, A, e)
            # The velocity limit, then q_{k+1} = clamp(q_k + dt·qd_k), joint by joint. Both clamps are
            # np.clip's: max with the lower bound, then min with the upper one.
            if scale_limit:
                qd = control.limit_scale_scalar(u, v_hi)
            else:
                qd = []
                for x, lo, hi in zip(u, v_lo, v_hi, strict=True):
                    if x < lo:
                        x = lo
                    if x > hi:
                        x = hi
                    qd.append(x)
            rows.append((*q, *qd, *u, *e_pos, *e_ori, *pose))
            q_next = []
            for a, b, lo, hi in zip(q, qd, q_lo, q_hi, strict=True):
                a = a + dt * b
                if a < lo:
                    a = lo
                if a > hi:
                    a = hi
                q_next.append(a)
            q = q_next
            q_arr = np.array(q)

        self.q = q
        table = np.array(rows).reshape(n, 3 * nv + 13)
        q_c, qd_c, u_c, e_pos_c, e_ori_c, X_c = (
            np.ascontiguousarray(table[None, :, a:b]) for a, b in _splits(nv)
        )
        return _Raw(
            q_c,
            qd_c,
            u_c,
            e_pos_c,
            e_ori_c,
            X=X_c,
            J=J_buf[None],
            goal=goal_buf[None],
            lam=lam_buf[None],
            reset=reset_buf[None],
            fallback=fallback_buf[None],
            q_end=np.array(q)[None],
        )


def _splits(nv: int) -> list[tuple[int, int]]:
    """Column ranges of q, qd, u, e_pos, e_ori and the tool pose in a row of ``_Single``'s table."""
    ends = np.cumsum([0, nv, nv, nv, 3, 3, 7]).tolist()
    return list(zip(ends[:-1], ends[1:], strict=True))


class _Batch:
    """B runs in lockstep: one Pinocchio call per run, then one numpy call per stage for all of them."""

    def __init__(self, plans: list[Plan]):
        self.plans = plans
        stack = np.stack
        kins = [Kinematics(p.robot) for p in plans]
        self.updates = [k.updater() for k in kins]
        self.frob2_bound = np.array([k.jacobian_frobenius_bound() for k in kins])
        self.events = _events_by_step(plans)
        # Per-run constants, stacked on the batch axis.
        self.dt = np.array([p.dt_s for p in plans])[:, None]
        self.v_max = stack([p.v_max_rad_s for p in plans])
        self.q_lo, self.q_hi = stack([p.q_lower for p in plans]), stack([p.q_upper for p in plans])
        self.q_reset = stack([p.q_reset for p in plans])
        self.gain = np.array([p.reset_gain_per_s for p in plans])[:, None]
        self.scale = np.array([p.scale_limit for p in plans])
        self.adaptive = np.array([p.adaptive is not None for p in plans])
        self.lam_max = np.array([p.adaptive[0] if p.adaptive else 0.0 for p in plans])
        self.eps = np.array([p.adaptive[1] if p.adaptive else 1.0 for p in plans])
        # Per-run state that the schedule switches.
        self.q = stack([p.q0 for p in plans]).astype(float)
        self.lam = np.array([p.lam for p in plans], dtype=float)
        # K_position and K_orientation of each run, stacked: (B, 2, 3, 3), as control.weighted_error does.
        self.K = stack([stack([p.K_position, p.K_orientation]) for p in plans]).astype(float)
        self.goal = np.array([p.initial_goal for p in plans], dtype=np.int32)
        self.reset = np.zeros(len(plans), dtype=bool)
        self.goal_xyz = stack([p.base_from_goal[g, :3, 3] for p, g in zip(plans, self.goal, strict=True)])
        self.goal_wxyz = [tuple(p.goal_quat_wxyz[g].tolist()) for p, g in zip(plans, self.goal, strict=True)]
        self._derive()

    def _derive(self) -> None:
        """What follows from λ and K: the damping term 2λ²I of each run, whether it may need the
        fallback, and the columns of K (so that the weighted error is control.matvec3 without slicing)."""
        damping = 2.0 * (self.lam * self.lam)  # as control.dls
        self.D = damping[:, None, None] * control.eye(6)  # as control.damped_gram adds it
        self.check = control.needs_fallback_check(damping, self.frob2_bound).any()
        self.K_cols = [np.ascontiguousarray(self.K[..., c]) for c in range(3)]

    def q_now(self) -> list[np.ndarray]:
        return list(self.q)

    def goal_now(self) -> list[int]:
        return self.goal.tolist()

    def _apply(self, i: int, ev: Event) -> None:
        if ev.goal is not None:
            self.goal[i] = ev.goal
            self.goal_xyz[i] = self.plans[i].base_from_goal[ev.goal, :3, 3]
            self.goal_wxyz[i] = tuple(self.plans[i].goal_quat_wxyz[ev.goal].tolist())
        if ev.lam is not None:
            self.lam[i] = ev.lam
        if ev.K_position is not None:
            self.K[i] = ev.K_position, ev.K_orientation
        if ev.reset is not None:
            self.reset[i] = ev.reset

    def run(self, k0: int, n: int) -> _Raw:
        B, nv = len(self.plans), self.plans[0].nv
        # Step-major buffers: each step fills one contiguous (B, ...) block.
        J_all, X_all = np.empty((n, B, 6, nv)), np.empty((n, B, 7))
        rec = {name: np.empty((n, B, nv)) for name in ("q", "qd", "u")}
        ev_all = np.empty((n, B, 2, 3))  # e_pos and e_ori, stacked
        goal_buf, lam_buf = np.empty((n, B), dtype=np.int32), np.empty((n, B))
        reset_buf, fallback_buf = np.empty((n, B), dtype=bool), np.zeros((n, B), dtype=bool)
        goal_buf[:], lam_buf[:], reset_buf[:] = self.goal, self.lam, self.reset  # until the next event
        updates, events = self.updates, self.events
        dt, q_lo, q_hi = self.dt, self.q_lo, self.q_hi
        v_hi = self.v_max
        v_lo = -v_hi
        maximum, minimum, matmul, solve1, subtract = (
            np.maximum,
            np.minimum,
            np.matmul,
            control.solve1,
            np.subtract,
        )
        orientation_error = control.orientation_error_scalar
        any_adaptive, any_scale = bool(self.adaptive.any()), bool(self.scale.any())
        q = self.q

        for j in range(n):
            if k0 + j in events:
                for i, ev in events[k0 + j]:
                    self._apply(i, ev)
                self._derive()
                goal_buf[j:], lam_buf[j:], reset_buf[j:] = self.goal, self.lam, self.reset
            Jv, Xv = J_all[j], X_all[j]
            for i, (update, q_i) in enumerate(zip(updates, q, strict=True)):
                Jv[i], Xv[i] = update(q_i)

            ev = ev_all[j]
            subtract(self.goal_xyz, Xv[:, :3], out=ev[:, 0])
            # The quaternion error run by run on floats: cheaper than ~25 numpy calls on (B, 3) arrays,
            # and the same bits as control.orientation_error.
            ev[:, 1] = [
                orientation_error(*g, x[6], x[3], x[4], x[5])
                for g, x in zip(self.goal_wxyz, Xv.tolist(), strict=True)
            ]
            K0, K1, K2 = self.K_cols  # control.weighted_error, both blocks at once: (B, 2, 3) → (B, 6)
            e = ((K0 * ev[..., 0:1] + K1 * ev[..., 1:2]) + K2 * ev[..., 2:3]).reshape(B, 6)
            lam_k, D, check = self.lam, self.D, self.check
            if any_adaptive:
                sigma_min = np.linalg.svd(Jv, compute_uv=False)[:, -1]
                lam_k = np.where(
                    self.adaptive, control.adaptive_lambda(sigma_min, self.lam_max, self.eps), lam_k
                )
                damping = 2.0 * (lam_k * lam_k)
                D = damping[:, None, None] * control.eye(6)
                check = control.needs_fallback_check(damping, self.frob2_bound).any()
                lam_buf[j] = lam_k
            if check:  # some λ small enough that J Jᵀ + 2λ²I may be singular: the full DLS
                u, fallback_buf[j] = control.dls(Jv, e, lam_k, self.frob2_bound)
            else:  # control.dls without the fallback test, which cannot trigger
                Jt = Jv.transpose(0, 2, 1)
                A = matmul(Jv, Jt)
                A += D
                u = matmul(Jt, solve1(A, e)[:, :, None])[:, :, 0]  # control.solve_dls
            reset = self.reset
            if reset.any():
                u = np.where(reset[:, None], self.gain * (self.q_reset - q), u)
                fallback_buf[j] &= ~reset
            qd = minimum(maximum(u, v_lo), v_hi)  # np.clip(u, −v, v)
            if any_scale:
                qd = np.where(self.scale[:, None], control.limit_scale(u, v_hi).qd, qd)

            rec["q"][j], rec["qd"][j], rec["u"][j] = q, qd, u
            q = minimum(maximum(q + dt * qd, q_lo), q_hi)  # np.clip(q + dt·qd, q_lo, q_hi)

        self.q = q
        # Run-major again, contiguous per run, for _finish and the recorders.
        return _Raw(
            **{name: _run_major(a) for name, a in rec.items()},
            e_pos=_run_major(ev_all[:, :, 0]),
            e_ori=_run_major(ev_all[:, :, 1]),
            X=_run_major(X_all),
            J=_run_major(J_all),
            goal=_run_major(goal_buf),
            lam=_run_major(lam_buf),
            reset=_run_major(reset_buf),
            fallback=_run_major(fallback_buf),
            q_end=q.copy(),
        )


def _run_major(a: np.ndarray) -> np.ndarray:
    """(n, B, ...) → (B, n, ...), C-contiguous."""
    return np.ascontiguousarray(np.swapaxes(a, 0, 1))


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
