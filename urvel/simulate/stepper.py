"""B runs of one robot model, stepped together for a chunk of steps: what the loop itself produces.

Each step: the schedule's switches due at this step, one Pinocchio call per run for J and the tool pose
at q_k, then one call of the controller (control.Controller.step_row) for the law of the whole batch. A run
alone is a batch of one, so it gives the same bits alone as inside any batch.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from urvel import control
from urvel.control.user import LawFailed, State, UserController
from urvel.plan import Plan, Switch
from urvel.robots.kinematics import Kinematics
from urvel.scenario.bulk import gc_paused


@dataclass
class Raw:
    """One chunk of B runs × n steps, run-major; ``simulate`` adds the monitoring and the time stamps."""

    record: dict[str, np.ndarray]  # each field of control.record_dtype, (B, n, ...), C-contiguous
    X: np.ndarray  # (B, n, 7) tool pose: x y z [m], qx qy qz qw
    J: np.ndarray  # (B, n, 6, nv): a view of the step-major buffer, only ever read


class Stepper:
    """The law's state for B runs (``runs``, control.run_dtype) and the schedule that switches it.

    ``law``: a user's law (urvel.control.user) in place of the built-in one. Where it fails, ``run``
    returns the steps before the failing one, and ``failure`` holds the LawFailed, its step set.
    """

    def __init__(self, plans: list[Plan], law: Callable[[State], object] | None = None):
        self.plans = plans
        self.failure: LawFailed | None = None
        kins = [Kinematics(p.robot) for p in plans]
        self.updates = [k.updater() for k in kins]
        self.switches: dict[int, list[tuple[int, Switch]]] = defaultdict(list)
        with gc_paused():  # a long schedule's thousands of entries (urvel.scenario.bulk)
            for i, p in enumerate(plans):
                for sw in p.events:
                    self.switches[sw.step].append((i, sw))
        runs = self.runs = np.zeros(len(plans), control.run_dtype(plans[0].nv))
        for name in ("dt_s", "reset_gain_per_s", "v_max_rad_s", "q_lower", "q_upper", "q_reset", "lam"):
            runs[name] = [getattr(p, name) for p in plans]
        runs["q"] = [p.q0 for p in plans]
        runs["K_position"] = [p.K_position for p in plans]
        runs["K_orientation"] = [p.K_orientation for p in plans]
        runs["scale_limit"] = [p.scale_limit for p in plans]
        runs["frob2_bound"] = [k.jacobian_frobenius_bound() for k in kins]
        control.set_damping(runs, [p.damping for p in plans])
        for i, p in enumerate(plans):
            self._set_goal(i, p.initial_goal)
        self.controller = control.Controller(runs) if law is None else UserController(runs, law)

    def _set_goal(self, i: int, g: int) -> None:
        run = self.runs[i]
        run["goal"] = g
        run["goal_position"] = self.plans[i].base_from_goal[g, :3, 3]
        run["goal_quat_wxyz"] = self.plans[i].goal_quat_wxyz[g]

    def _switch(self, i: int, sw: Switch) -> None:
        runs = self.runs  # stored through a field's column, a view: a record made per store cost 2 µs
        if sw.goal is not None:
            self._set_goal(i, sw.goal)
        if sw.lam is not None:
            runs["lam"][i] = sw.lam
        if sw.K_position is not None:
            runs["K_position"][i], runs["K_orientation"][i] = sw.K_position, sw.K_orientation
        if sw.reset is not None:
            runs["reset"][i] = sw.reset
        if sw.scale_limit is not None:
            runs["scale_limit"][i] = sw.scale_limit

    def q_now(self) -> list[np.ndarray]:
        return [q.copy() for q in self.runs["q"]]

    def goal_now(self) -> list[int]:
        return self.runs["goal"].tolist()

    def run(self, k0: int, n: int) -> Raw:
        """Steps k0 … k0+n−1 of every run."""
        B, nv = len(self.plans), self.plans[0].nv
        # Step-major buffers: each step fills one contiguous (B, ...) block.
        J_all, X_all = np.empty((n, B, 6, nv)), np.empty((n, B, 7))
        record = np.empty((n, B), control.record_dtype(nv))
        switches, step = self.switches, self.controller.step_row
        q = self.runs["q"]  # q[i]: a view, updated in place by the law
        stored = list(enumerate(zip(self.updates[:-1], q[:-1], strict=True)))
        update_last, q_last = self.updates[-1], q[-1]
        for j in range(n):
            if k0 + j in switches:
                for i, sw in switches[k0 + j]:
                    self._switch(i, sw)
            if stored:
                Jv, Xv = J_all[j], X_all[j]  # row views: a store through them costs less than J_all[j, i]
                for i, (update, q_i) in stored:
                    Jv[i], Xv[i] = update(q_i)
            J_last, X_last = update_last(q_last)  # the law stores the last run's (control/law.py: step)
            try:
                step(J_last, X_last, J_all, X_all, record, j)
            except LawFailed as exc:  # only a user law fails: the chunk ends before this step
                exc.step, self.failure = k0 + j, exc
                J_all, X_all, record = J_all[:j], X_all[:j], record[:j]
                break
        return Raw(
            record={name: _run_major(record[name]) for name in record.dtype.names},
            X=_run_major(X_all),
            J=np.swapaxes(J_all, 0, 1),
        )


def _run_major(a: np.ndarray) -> np.ndarray:
    """(n, B, ...) → (B, n, ...), C-contiguous."""
    return np.ascontiguousarray(np.swapaxes(a, 0, 1))
