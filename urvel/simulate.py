"""The fixed-step closed loop of SPEC §2, for one run or many runs stepped together.

Runs that share a robot and a step count advance in lockstep as one batch: each step, one Pinocchio call
per run for the pose and Jacobian, then one compiled call (kernel.step) for the control law of the whole
batch. A run alone is a batch of one, so it gives the same bits alone as inside any batch.

Only what feeds the next step is computed inside the loop. What is read off the samples afterwards (the
saturation flags, the position-limit hits and the monitoring quantities σ, w, κ) is computed once per
chunk, batched over its steps, by ``_finish`` and ``_monitor``; the monitoring runs on a second thread
while the next chunk steps.
Nothing here does I/O or reads the clock; the loop yields Chunks of samples and nothing else.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from urvel import control, kernel
from urvel.kinematics import Kinematics
from urvel.plan import Event, Plan
from urvel.streams import Chunk, Final

CHUNK_STEPS = 1000
# The share of a batch's runs whose monitoring runs on the second thread: stepping costs about 1.6 µs
# per run-step and the monitoring 2.2, so this share balances the two threads (measured, make bench).
MONITOR_THREAD_SHARE = 0.85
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
        kernel.warm_up(first.nv)
        self.final: list[Final] = []
        self.steps_done = 0

    def __iter__(self) -> Iterator[list[Chunk]]:
        plans = self.plans
        N = plans[0].n_steps
        stepper = _Stepper(plans)
        # The monitoring quantities of a chunk (kernel.monitor, which runs without the GIL) are computed
        # while the next chunk steps: those of the first `share` runs on a second thread, those of the
        # rest on this one once it has stepped. Each run's quantities come from one thread, in step
        # order, so the split changes no bit; everything else stays on this thread.
        share = min(len(plans), max(1, round(MONITOR_THREAD_SHARE * len(plans))))
        with ThreadPoolExecutor(max_workers=1, thread_name_prefix="urvel-monitor") as pool:
            pending: tuple[_Raw, int, Future] | None = None
            rotations = np.tile(np.eye(6), (len(plans), 1, 1))  # see kernel.monitor
            for k0 in range(0, N, self.chunk_steps):
                n = min(self.chunk_steps, N - k0)
                raw = stepper.run(k0, n)
                if pending is not None:
                    yield self._deliver(*pending, rotations[share:])
                pending = raw, k0, pool.submit(_monitor, raw.J[:share], rotations[:share])
            if pending is not None:
                yield self._deliver(*pending, rotations[share:])
        self.final = [
            self._final(p, q, g) for p, q, g in zip(plans, stepper.q_now(), stepper.goal_now(), strict=True)
        ]

    def _deliver(self, raw: _Raw, k0: int, first_runs: Future, rotations_rest: np.ndarray) -> list[Chunk]:
        """The chunk's Chunks: the monitoring of the runs after the thread's share is computed here, then
        joined to the thread's (``first_runs``)."""
        n_here = len(rotations_rest)
        if n_here == 0:
            m = first_runs.result()
        else:  # this thread's part first, while the other one finishes its own
            rest = _monitor(raw.J[-n_here:], rotations_rest)
            m = control.Manipulability(
                *(np.concatenate(ab) for ab in zip(first_runs.result(), rest, strict=True))
            )
        chunks = _finish(self.plans, raw, k0, m)
        self.steps_done = k0 + raw.q.shape[1]
        return chunks

    def _final(self, plan: Plan, q: np.ndarray, goal: int) -> Final:
        kin = Kinematics(plan.robot)
        J, X = np.empty((6, plan.nv)), np.empty(7)
        kin.update(q, J, X)
        e_pos = plan.base_from_goal[goal, :3, 3] - X[:3]
        e_ori = control.orientation_error(plan.goal_quat_wxyz[goal], X[_WXYZ])
        return Final(plan.n_steps, q.copy(), X, e_pos, e_ori, goal)


def _monitor(J: np.ndarray, Q: np.ndarray) -> control.Manipulability:
    """σ, w, w_position, w_orientation and κ of every J (B, n, 6, nv) of a chunk (kernel.monitor).

    Q (B, 6, 6) is each run's Jacobi rotation, carried from chunk to chunk (updated in place).
    """
    B, n = J.shape[:2]
    sigma = np.empty((B, n, min(J.shape[2:])))
    w, w_position, w_orientation, kappa = (np.empty((B, n)) for _ in range(4))
    kernel.monitor(J, Q, sigma, w, w_position, w_orientation, kappa)
    return control.Manipulability(w, w_position, w_orientation, sigma, kappa)


def _finish(plans: list[Plan], r: _Raw, k0: int, m: control.Manipulability) -> list[Chunk]:
    """The Chunks of one stepped chunk: the flags, batched over runs and steps, and the monitoring ``m``."""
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


class _Stepper:
    """B runs of one robot model, stepped together: Pinocchio per run, then kernel.step for all of them.

    A run alone is a batch of one, so it gives the same bits alone as inside any batch.
    """

    def __init__(self, plans: list[Plan]):
        self.plans = plans
        stack = np.stack
        kins = [Kinematics(p.robot) for p in plans]
        self.updates = [k.updater() for k in kins]
        self.frob2_bound = np.array([k.jacobian_frobenius_bound() for k in kins])
        self.events = _events_by_step(plans)
        nv = plans[0].nv
        # Per-run parameters, one row each (kernel.PAR_*): fixed ones here, λ and reset set by _derive.
        self.par = np.zeros((len(plans), kernel.par_width(nv)))
        self.par[:, kernel.PAR_SCALE] = [p.scale_limit for p in plans]
        self.par[:, kernel.PAR_DT] = [p.dt_s for p in plans]
        self.par[:, kernel.PAR_GAIN] = [p.reset_gain_per_s for p in plans]
        for blk, name in enumerate(("v_max_rad_s", "q_lower", "q_upper", "q_reset")):
            c = kernel.PAR_BLOCKS + blk * nv
            self.par[:, c : c + nv] = stack([getattr(p, name) for p in plans])
        self.adaptive = np.array([p.adaptive is not None for p in plans])
        self.lam_max = np.array([p.adaptive[0] if p.adaptive else 0.0 for p in plans])
        self.eps = np.array([p.adaptive[1] if p.adaptive else 1.0 for p in plans])
        # Per-run state that the schedule switches.
        self.q = stack([p.q0 for p in plans]).astype(float)
        self.lam = np.array([p.lam for p in plans], dtype=float)
        self.K = stack([stack([p.K_position, p.K_orientation]) for p in plans]).astype(float)  # (B, 2, 3, 3)
        self.goal = np.array([p.initial_goal for p in plans], dtype=np.int32)
        self.reset = np.zeros(len(plans), dtype=bool)
        self.goal_pose = np.empty((len(plans), 7))  # x y z w qx qy qz
        for i, p in enumerate(plans):
            self._set_goal(i, p.initial_goal)
        self._derive(self.lam)

    def _set_goal(self, i: int, g: int) -> None:
        self.goal[i] = g
        self.goal_pose[i, :3] = self.plans[i].base_from_goal[g, :3, 3]
        self.goal_pose[i, 3:] = self.plans[i].goal_quat_wxyz[g]

    def _derive(self, lam: np.ndarray) -> None:
        """The damping 2λ² of each run, whether it may need the fallback, and the reset switches."""
        damping = 2.0 * (lam * lam)  # as control.dls
        self.par[:, kernel.PAR_DAMPING] = damping
        self.par[:, kernel.PAR_CHECK] = control.needs_fallback_check(damping, self.frob2_bound)
        self.par[:, kernel.PAR_RESET] = self.reset

    def q_now(self) -> list[np.ndarray]:
        return list(self.q)

    def goal_now(self) -> list[int]:
        return self.goal.tolist()

    def _apply(self, i: int, ev: Event) -> None:
        if ev.goal is not None:
            self._set_goal(i, ev.goal)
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
        rec = np.empty((n, B, kernel.rec_width(nv)))  # q, qd, u, e_pos, e_ori (kernel.step)
        goal_buf, lam_buf = np.empty((n, B), dtype=np.int32), np.empty((n, B))
        reset_buf, fallback_buf = np.empty((n, B), dtype=bool), np.zeros((n, B), dtype=bool)
        goal_buf[:], lam_buf[:], reset_buf[:] = self.goal, self.lam, self.reset  # until the next event
        e_weighted, pending = np.empty((B, 6)), np.zeros(B, dtype=bool)
        updates, events, step = self.updates, self.events, kernel.step
        q, goal_pose, K, par = self.q, self.goal_pose, self.K, self.par
        adaptive = self.adaptive if self.adaptive.any() else None
        runs = [(i, update, q[i]) for i, update in enumerate(updates)]  # q[i]: a view, updated in place

        for j in range(n):
            if k0 + j in events:
                for i, ev in events[k0 + j]:
                    self._apply(i, ev)
                self._derive(self.lam)
                goal_buf[j:], lam_buf[j:], reset_buf[j:] = self.goal, self.lam, self.reset
            Jv, Xv = J_all[j], X_all[j]
            for i, update, q_i in runs:
                Jv[i], Xv[i] = update(q_i)
            if adaptive is not None:  # λ_k from σ_min(J_k) (SPEC §1, adaptive damping)
                sigma_min = np.linalg.svd(Jv[adaptive], compute_uv=False)[:, -1]
                lam_k = self.lam.copy()
                lam_k[adaptive] = control.adaptive_lambda(
                    sigma_min, self.lam_max[adaptive], self.eps[adaptive]
                )
                self._derive(lam_k)
                lam_buf[j] = lam_k
            if step(Jv, Xv, q, goal_pose, K, par, rec[j], e_weighted, pending):
                for i in np.flatnonzero(pending):  # the exact test, and the SVD pseudoinverse if it fails
                    res = control.dls(Jv[i][None], e_weighted[i][None], lam_buf[j, i], self.frob2_bound[i])
                    kernel.apply_command(q[i], par[i], rec[j, i], res.u[0])
                    fallback_buf[j, i] = res.fallback[0]

        cols = [_run_major(rec[..., a:b]) for a, b in _splits(nv)]
        return _Raw(
            *cols,
            X=_run_major(X_all),
            J=np.swapaxes(J_all, 0, 1),  # a view: the largest array, and only read (monitor, ellipsoid)
            goal=_run_major(goal_buf),
            lam=_run_major(lam_buf),
            reset=_run_major(reset_buf),
            fallback=_run_major(fallback_buf),
            q_end=q.copy(),
        )


def _splits(nv: int) -> list[tuple[int, int]]:
    """Column ranges of q, qd, u, e_pos and e_ori in a record row (kernel.step)."""
    ends = np.cumsum([0, nv, nv, nv, 3, 3]).tolist()
    return list(zip(ends[:-1], ends[1:], strict=True))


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
