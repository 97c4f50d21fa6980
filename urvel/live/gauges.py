"""The page's readouts: sim time and speed, the two manipulability gauges, σ_min with its warning, the
saturated joints, and live plots of q, qd and the errors over the last seconds (uPlot).

The gauges run from 0 to a bound: w_orientation's is exact ((nv/3)^(3/2), urvel.recorders.rerun.layout);
w_position has none as simple (it scales with the arm's size cubed), so its gauge runs to the largest
value over a fixed sample of configurations within the joint limits (1.05× it, rounded up), measured once.
"""

from __future__ import annotations

import html
import math

import numpy as np
import viser
from viser import uplot

from urvel.control.monitoring import NEAR_SINGULAR_SIGMA, monitor
from urvel.live.readout import HISTORY_S, Readout
from urvel.plan import Plan
from urvel.recorders.rerun.layout import series_colors, w_orientation_bound
from urvel.robots.kinematics import Kinematics, seeded_configurations

PLOT_EVERY = 4  # the plots are redrawn every fourth refresh (5 Hz): they cost the most to send and draw
SAMPLES = 256  # configurations sampled for the w_position gauge's range
_RED, _AMBER, _GREEN = "#d9480f", "#f08c00", "#2b8a3e"
_TAB_BLUE, _TAB_ORANGE = (31, 119, 180), (255, 127, 14)  # the errors' lines (tab10, as the joints')


def w_position_range(plan: Plan) -> float:
    """1.05 × the largest w_position = √det(J_p J_pᵀ) [m³] over ``SAMPLES`` seeded configurations within
    the limits, as the loop's monitoring computes it."""
    kin = Kinematics(plan.robot)
    J, X = np.empty((1, SAMPLES, 6, plan.nv)), np.empty(7)
    for i, q in enumerate(seeded_configurations(plan.q_lower, plan.q_upper, SAMPLES)):
        kin.update(q, J[0, i], X)
    best = float(monitor(J, np.eye(6)[None].copy()).w_position.max())
    return float(f"{1.05 * best:.2g}") if best > 0 else 1.0


def sigma_warning_below(plan: Plan) -> float:
    """σ_min under which the page warns: the adaptive damping's threshold ε, else NEAR_SINGULAR_SIGMA."""
    return plan.adaptive[1] if plan.adaptive is not None else NEAR_SINGULAR_SIGMA


def _css(rgb: tuple[int, int, int]) -> str:
    return f"rgb({rgb[0]},{rgb[1]},{rgb[2]})"


def gauge_html(label: str, value: float, top: float, unit: str) -> str:
    """A horizontal gauge: the label and value, a bar from 0 to ``top``, the range below it."""
    frac = 0.0 if not math.isfinite(value) else min(1.0, max(0.0, value / top))
    shown = "–" if not math.isfinite(value) else f"{value:.4g}"
    colour = _RED if frac < 0.05 else _AMBER if frac < 0.15 else _GREEN
    return (
        f'<div style="font-size:0.8em;margin:2px 0 6px 0" data-gauge="{label}">'
        f'<div style="display:flex;justify-content:space-between"><code>{label}</code>'
        f"<b>{shown} {unit}</b></div>"
        f'<div style="background:#e9ecef;border-radius:3px;height:10px">'
        f'<div style="width:{100 * frac:.1f}%;background:{colour};height:10px;border-radius:3px"></div></div>'
        f'<div style="display:flex;justify-content:space-between;color:#868e96">'
        f"<span>0</span><span>range 0 – {top:.3g} {unit}</span></div></div>"
    )


class Readouts:
    """The readout widgets in the current GUI container; ``update(readout)`` refreshes them."""

    def __init__(self, gui: viser.GuiApi, plan: Plan):
        self.joints = list(plan.robot.joint_names)
        self.w_position_top = w_position_range(plan)
        self.w_orientation_top = w_orientation_bound(plan.nv)
        self.sigma_warn = sigma_warning_below(plan)
        self._refreshes = 0
        self.status = gui.add_html("")
        self.gauges = gui.add_html("")
        self.sigma = gui.add_html("")
        self.saturated = gui.add_html("")
        colours = series_colors(self.joints)
        nan = np.full(2, np.nan)
        time_axis = uplot.Series(label="t [s]")

        def chart(title: str, names: list[str], rgb: list[tuple[int, int, int]]) -> viser.GuiUplotHandle:
            series = (
                time_axis,
                *(uplot.Series(label=n, stroke=_css(c), width=1.5) for n, c in zip(names, rgb, strict=True)),
            )
            return gui.add_uplot(
                data=(np.array([0.0, HISTORY_S]), *([nan] * len(names))), series=series, title=title,
                height=170, aspect=2.0, scales={"x": {"time": False}}, cursor={"show": False},
            )  # fmt: skip

        self.q_plot = chart("q [rad]", self.joints, colours["q"])
        self.qd_plot = chart("qd [rad/s]", self.joints, colours["qd"])
        self.error_plot = chart(
            "errors: ‖e_pos‖ [m], θ [rad]", ["‖e_pos‖ [m]", "θ [rad]"], [_TAB_BLUE, _TAB_ORANGE]
        )

    def update(self, r: Readout) -> None:
        state = "stopped" if not r.running else "paused" if r.paused else "running"
        asked = "max" if r.speed is None else f"{r.speed:g}×"
        self.status.content = (
            f'<div style="font-size:0.85em" data-readout="status">sim time <b data-readout="t_s">{r.t_s:.2f} s</b>'
            f' · step {r.steps} · speed <b data-readout="speed_achieved">{r.speed_achieved:.2f}×</b>'
            f" (asked {asked}) · {state} · target <b>{html.escape(r.target)}</b>"
            f' · λ <b data-readout="lam">{r.lam:.3g}</b></div>'
        )
        self.gauges.content = gauge_html("w_position", r.w_position, self.w_position_top, "m³") + gauge_html(
            "w_orientation", r.w_orientation, self.w_orientation_top, ""
        )
        near = math.isfinite(r.sigma_min) and r.sigma_min < self.sigma_warn
        warning = (
            f' <span style="color:white;background:{_RED};padding:1px 5px;border-radius:3px"'
            f' data-readout="singular-warning">⚠ near a singularity (σ_min &lt; {self.sigma_warn:g})</span>'
            if near
            else ""
        )
        shown = "–" if not math.isfinite(r.sigma_min) else f"{r.sigma_min:.4g}"
        self.sigma.content = f'<div style="font-size:0.85em">σ_min = <b>{shown}</b>{warning}</div>'
        chips = "".join(
            f'<span style="padding:1px 4px;margin-right:3px;border-radius:3px;'
            f'background:{_RED if s else "#e9ecef"};color:{"white" if s else "#495057"}">{html.escape(j)}</span>'
            for j, s in zip(self.joints, r.saturated, strict=True)
        )
        self.saturated.content = (
            f'<div style="font-size:0.75em;display:flex;flex-wrap:wrap;gap:2px">saturated: {chips}</div>'
        )
        self._refreshes += 1
        h = r.history
        if h and len(h["t_s"]) >= 2 and (self._refreshes % PLOT_EVERY == 1 or not r.running):
            t = h["t_s"]
            self.q_plot.data = (t, *h["q_rad"].T)
            self.qd_plot.data = (t, *h["qd_rad_s"].T)
            self.error_plot.data = (t, h["position_error_m"], h["orientation_error_rad"])
