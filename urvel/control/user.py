"""A user's own control law in the loop: ``urvel run SCENARIO --law FILE.py:FUNCTION`` (docs/control-law.md).

The law is a Python function ``u = FUNCTION(s)`` called once per run and step, outside reset mode, with
``s`` a read-only ``State`` of that step. Its command u (nv,) [rad/s] replaces steps 1–6 of the built-in
law; urvel then applies the scenario's velocity limit and integrates it with the built-in code
(``law.apply_command``). Everything else is the built-in controller's, which runs first on each step:
the adaptive λ_k (so ``s.lam`` includes it), the recorded errors e_pos and e_ori, and the reset mode's
command u = g·(q_reset − q), which a user law never replaces.

The law is carried as plain data (``UserLaw``: its source text and function name) so that it pickles to
a Dask worker, which compiles it there. Nothing here reads a file: the command line does (urvel.cli_options.load_law).
"""

from __future__ import annotations

import sys
import types
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from urvel.control.controller import Controller
from urvel.control.law import apply_command
from urvel.errors import ScenarioError


@dataclass(frozen=True)
class State:
    """What a user law gets at step k of one run: read-only float64 arrays, SI units, base_link axes.

    J (6, nv): tool0's Jacobian, Pinocchio's LOCAL_WORLD_ALIGNED, rows [v; ω]. position, goal_position
    (3,) [m]: t_c and t_d. quaternion, goal_quaternion (4,) [w, x, y, z]: R_c and R_d. K_position,
    K_orientation (3, 3) [1/s]: the gains in force. lam: λ_k, adaptive damping included. dt [s].
    """

    J: np.ndarray
    position: np.ndarray
    goal_position: np.ndarray
    quaternion: np.ndarray
    goal_quaternion: np.ndarray
    K_position: np.ndarray
    K_orientation: np.ndarray
    lam: float
    dt: float


def state_of(J: np.ndarray, X: np.ndarray, run: np.void) -> State:
    """The State of one run from its J (6, nv), Pinocchio pose X (x y z qx qy qz qw) and params.run_dtype.

    One read-only copy holds every array (one numpy call instead of nine: the law runs every step), so
    the law cannot reach the loop's buffers, nor make a view of it writeable.
    """
    nv = J.shape[1]
    flat = np.concatenate(
        (J.ravel(), X[:3], run["goal_position"], X[6:7], X[3:6], run["goal_quat_wxyz"],
         run["K_position"].ravel(), run["K_orientation"].ravel())
    )  # fmt: skip
    flat.flags.writeable = False
    i = 6 * nv
    return State(
        J=flat[:i].reshape(6, nv),
        position=flat[i : i + 3],
        goal_position=flat[i + 3 : i + 6],
        quaternion=flat[i + 6 : i + 10],
        goal_quaternion=flat[i + 10 : i + 14],
        K_position=flat[i + 14 : i + 23].reshape(3, 3),
        K_orientation=flat[i + 23 : i + 32].reshape(3, 3),
        lam=float(run["lam"]),
        dt=float(run["dt_s"]),
    )


def check_damping(law: UserLaw | None, plans: list, file: str) -> None:
    """A law of one's own replaces the damped least-squares law and is given its λ (constant, or adaptive's
    λ_k); sdls, to_limit and kappa are built-in laws of their own, so ``--law`` refuses them (exit 2)."""
    if law is None:
        return
    for plan in plans:
        if plan.damping.kind not in ("constant", "adaptive"):
            raise ScenarioError(
                file,
                "controller.damping",
                f"--law takes constant or adaptive damping, not {plan.damping.kind}",
            )


class LawFailed(Exception):
    """The user law raised, or returned no valid command; ``run``: the run's index in its batch."""

    def __init__(self, what: str, run: int):
        super().__init__(what)
        self.what, self.run = what, run
        self.step: int | None = None  # set by the loop, which knows the step

    def line(self, law: UserLaw) -> str:
        """The one line of the failure: ``FILE.py:FUNCTION: step k: what was wrong``."""
        return f"{law.label}: step {self.step}: {self.what}"


@dataclass(frozen=True)
class UserLaw:
    """A user law as plain data: the file's name (as given) and text, and the function's name."""

    filename: str
    source: str
    function: str

    @property
    def label(self) -> str:
        """FILE.py:FUNCTION, as on the command line."""
        return f"{self.filename}:{self.function}"

    def module(self) -> types.ModuleType:
        """The file run as a fresh module (registered, so that dataclasses and pickling inside it work)."""
        name = f"urvel_user_law_{abs(hash((self.source, self.filename))):x}"
        module = types.ModuleType(name)
        module.__file__ = self.filename
        try:
            code = compile(self.source, self.filename, "exec")
        except SyntaxError as exc:
            raise ScenarioError(self.filename, f"line {exc.lineno}", exc.msg) from None
        sys.modules[name] = module
        try:
            exec(code, module.__dict__)
        except Exception as exc:
            del sys.modules[name]  # a file that failed to run is not left registered
            raise ScenarioError(self.filename, "", f"running the file raised {_raised(exc)}") from None
        return module

    def load(self, module: types.ModuleType | None = None) -> Callable[[State], object]:
        """The law function (from ``module``, or the file run afresh); ScenarioError (bad input) if the file
        does not run or has no such callable."""
        found = getattr(module or self.module(), self.function, None)
        if found is None:
            raise ScenarioError(self.filename, self.function, "no such function in the file")
        if not callable(found):
            raise ScenarioError(
                self.filename, self.function, f"not a function (of type {type(found).__name__})"
            )
        return found


def _raised(exc: BaseException) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())


def checked_command(result: object, nv: int) -> np.ndarray:
    """The law's result as a command u (nv,) of finite floats, or ValueError saying what is wrong."""
    if result is None:
        raise ValueError(f"returned None, expected a joint velocity command of shape ({nv},)")
    try:
        u = np.asarray(result, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"returned a {type(result).__name__}, not numbers") from None
    if u.shape != (nv,):
        raise ValueError(f"returned shape {u.shape}, expected ({nv},)")
    bad = np.flatnonzero(~np.isfinite(u))
    if len(bad):
        raise ValueError(f"returned a non-finite command: u[{bad[0]}] = {u[bad[0]]}")
    return u


class UserController:
    """Controller.step with the user's command outside reset mode (same interface, see the module)."""

    def __init__(self, runs: np.ndarray, law: Callable[[State], object]):
        self.runs, self.law = runs, law
        self.builtin = Controller(runs)

    def step_row(self, J_last, X_last, J_steps, X_steps, records, j: int) -> None:
        """Controller.step_row: row j of a chunk's buffers, the last run's arrays given apart."""
        J_steps[j, -1], X_steps[j, -1] = J_last, X_last
        self.step(J_steps[j], X_steps[j], records[j])

    def step(self, J: np.ndarray, X: np.ndarray, record: np.ndarray) -> None:
        """Step k of every run; LawFailed if the law fails for one (the runs before it have stepped)."""
        runs = self.runs
        q_k = runs["q"].copy()
        self.builtin.step(J, X, record)  # λ_k, the recorded errors, reset mode
        for b in np.flatnonzero(~runs["reset"]):
            runs["q"][b] = q_k[b]  # undo the built-in command's integration
            try:
                result = self.law(state_of(J[b], X[b], runs[b]))
            except Exception as exc:
                raise LawFailed(f"raised {_raised(exc)}", int(b)) from None
            try:
                u = checked_command(result, q_k.shape[1])
            except ValueError as exc:
                raise LawFailed(str(exc), int(b)) from None
            apply_command(runs, record, b, u, False)
