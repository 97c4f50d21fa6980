"""What the dashboard shows of a live session: the latest sample and the last seconds of a few curves.

The session's loop thread builds a new ``Readout`` after every call of the loop and swaps it in whole;
the page reads whichever is current (no lock: a reference is replaced atomically), so it never sees
half of one.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from urvel.streams import Chunk

HISTORY_S = 10.0  # the plots show the last 10 s of sim time
HISTORY_POINTS = 500  # … as at most this many points


@dataclass(frozen=True)
class Readout:
    """The state of a live session after its latest step (all in the robot's base frame)."""

    t_s: float  # sim time reached [s]
    steps: int  # steps done
    speed_achieved: float  # sim seconds per wall-clock second over the last second
    speed: float | None  # the speed asked for; None: as fast as it can
    paused: bool
    running: bool  # False once the session has stopped
    target: str  # the active goal
    lam: float  # λ: the set value (constant damping) or λ_k at the last step (adaptive)
    K_position: float  # the gains' scalar: c for c·I, else trace/3 [1/s]
    K_orientation: float
    velocity_limit: str  # "clip" or "scale"
    reset: bool
    q_rad: np.ndarray  # (nv,)
    qd_rad_s: np.ndarray  # (nv,) after the limit
    position_error_m: float
    orientation_error_rad: float
    w_position: float  # √det(J_p J_pᵀ) [m³]
    w_orientation: float  # √det(J_o J_oᵀ)
    sigma_min: float  # the smallest singular value of J
    saturated: np.ndarray  # (nv,) bool: the velocity limit changed this joint's command
    history: dict[str, np.ndarray] = field(default_factory=dict)  # see History.arrays
    message: str = ""  # the last refusal or notice for the page, if any


class History:
    """The last ``HISTORY_S`` of sim time, one sample every ``stride`` steps, in a ring buffer."""

    def __init__(self, nv: int, dt_s: float):
        self.stride = max(1, round(HISTORY_S / dt_s / HISTORY_POINTS))
        self.n = 0  # samples kept so far
        self.t_s = np.zeros(HISTORY_POINTS)
        self.q_rad = np.zeros((HISTORY_POINTS, nv))
        self.qd_rad_s = np.zeros((HISTORY_POINTS, nv))
        self.position_error_m = np.zeros(HISTORY_POINTS)
        self.orientation_error_rad = np.zeros(HISTORY_POINTS)

    def add(self, c: Chunk) -> None:
        idx = np.flatnonzero(c.step % self.stride == 0)
        m = len(idx)
        idx = idx[-HISTORY_POINTS:]  # a chunk longer than the window keeps its end
        j = (self.n + m - len(idx) + np.arange(len(idx))) % HISTORY_POINTS
        self.t_s[j] = c.t_ns[idx] / 1e9
        self.q_rad[j], self.qd_rad_s[j] = c.q[idx], c.qd[idx]
        self.position_error_m[j] = c.position_error_m[idx]
        self.orientation_error_rad[j] = c.orientation_error_rad[idx]
        self.n += m

    def arrays(self) -> dict[str, np.ndarray]:
        """``t_s`` (P,), ``q_rad`` and ``qd_rad_s`` (P, nv), ``position_error_m`` and
        ``orientation_error_rad`` (P,): oldest first, copies."""
        order = np.arange(max(0, self.n - HISTORY_POINTS), self.n) % HISTORY_POINTS
        names = ("t_s", "q_rad", "qd_rad_s", "position_error_m", "orientation_error_rad")
        return {name: getattr(self, name)[order] for name in names}
