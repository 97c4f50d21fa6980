"""Where everything sits in run.rrd: entity paths, timelines, the plotted series (names, colours, values)
and the default blueprint. ``scene.py`` logs the static content, ``recorder.py`` the per-chunk columns.

Frames are the robot's link names (``urvel.robots.chain``); the tool, targets, error arrow and ellipsoid hang off
``robot.base_frame``.
"""

from __future__ import annotations

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from urvel.plan import Plan
from urvel.streams import Chunk

APPLICATION_ID = "urvel"
VIEWER_ROOT = "tf#/"  # the viewer's root frame; the robot's root link is attached to it

# Entity paths.
ROBOT = "robot"  # the URDF's visuals as Rerun's loader logs them, or robot/skeleton/…
ROOT_TRANSFORM = "transforms/root"
TOOL = "tool"
ELLIPSOID = "ellipsoid"
ERROR_VECTOR = "error_vector"
EVENTS = "events"


def joint_entity(joint: str) -> str:
    """A moving joint's time-indexed Transform3D (parent link → child link)."""
    return f"transforms/joints/{joint}"


def fixed_entity(joint: str) -> str:
    """A fixed joint's static Transform3D."""
    return f"transforms/fixed/{joint}"


def goal_entity(name: str, singular: bool) -> str:
    return f"{'singular' if singular else 'targets'}/{name}"


def goal_label_entity(name: str, singular: bool) -> str:
    """A goal's name, lifted above its frame on a leader line (scene.label_heights_m)."""
    return f"{goal_entity(name, singular)}/label"


def time_columns(step: np.ndarray, t_ns: np.ndarray) -> list[rr.TimeColumn]:
    """``sim_time`` from integer nanoseconds (float seconds would truncate: 2.05 s → 2.049999999 s), ``step``."""
    return [
        rr.TimeColumn("sim_time", duration=np.asarray(t_ns, dtype=np.int64).astype("timedelta64[ns]")),
        rr.TimeColumn("step", sequence=step),
    ]


_XYZ = ("x", "y", "z")


def joint_label(joint: str) -> str:
    """A joint's line name in the plots: ``elbow`` for ``elbow_joint`` (a short legend covers less)."""
    return joint.removesuffix("_joint") or joint


def series_names(joint_names: list[str]) -> dict[str, list[str]]:
    """The plotted entities and the name of each of their lines, in column order."""
    joints = [joint_label(j) for j in joint_names]
    return {
        "q": joints,
        "qd": joints,
        "u": joints,
        "error/position_m": ["‖e_pos‖", *(f"e_pos.{a}" for a in _XYZ)],
        "error/orientation_rad": ["θ = ‖e_ori‖", *(f"e_ori.{a}" for a in _XYZ)],
        "manipulability/position": ["w_position"],
        "manipulability/orientation": ["w_orientation"],
        "manipulability/full": ["w"],
        "sigma_min": ["σ_min"],
        "sigma": [f"σ{i + 1}" for i in range(6)],
        "kappa": ["κ"],
        "lambda": ["λ"],
        "flags": ["saturated", "reset", "pinv fallback", "κ = ∞"],
    }


# matplotlib's tab10, so that a joint has one colour in every plot and neighbours are easy to tell apart.
_TAB10 = [
    (31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
    (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207),
]  # fmt: skip
# ‖e‖ light, as the viewer is dark; x, y, z red, green, blue, as the axes are drawn.
_NORM_XYZ_RGB = [(235, 235, 235), (214, 39, 40), (44, 160, 44), (31, 119, 180)]


def series_colors(joint_names: list[str]) -> dict[str, list[tuple[int, int, int]]]:
    """One colour per line of ``series_names``; lines that share a plot get distinct ones."""
    joints = [_TAB10[i % len(_TAB10)] for i in range(len(joint_names))]
    blue, orange, green, red, purple, brown, _, grey = _TAB10[:8]
    return {
        "q": joints,
        "qd": joints,
        "u": joints,
        "error/position_m": _NORM_XYZ_RGB,
        "error/orientation_rad": _NORM_XYZ_RGB,
        "manipulability/position": [blue],
        "manipulability/orientation": [purple],
        "manipulability/full": [orange],
        "sigma_min": [green],
        "sigma": _TAB10[:6],
        "kappa": [brown],
        "lambda": [grey],
        "flags": [red, blue, orange, brown],
    }


def error_vectors(c: Chunk) -> np.ndarray:
    """The error arrow's vectors (n, 3) [m]: e_pos, and zero while reset is on (the loop then drives the
    joints to q_reset, not the tool to the goal, so an arrow to the goal would mislead)."""
    return np.where(c.reset[:, None], 0.0, c.e_pos)


def lambda_range(plan: Plan) -> tuple[float, float]:
    """The λ plot's fixed y-axis: 0 to a little above the largest λ the run can use (constant λ would
    otherwise autoscale to ±1, where 0.05 looks like 0)."""
    values = [plan.lam, *(ev.lam for ev in plan.events if ev.lam is not None)]
    if plan.adaptive is not None:
        values.append(plan.adaptive[0])
    top = max(values)
    return (0.0, 1.5 * top if top > 0 else 0.1)


def series_values(c: Chunk) -> dict[str, np.ndarray]:
    """The values of ``series_names``' entities for one chunk: (n,) or (n, k) arrays.

    κ is +inf where σ_min = 0; the viewer sizes a plot's y-axis from the minimum and maximum of its
    points and falls back to [-1, 1] on an infinite one, which would hide the whole κ curve. So the κ
    line has a gap there (NaN), and the flag "κ = ∞" is 1 at exactly those steps.
    """
    infinite = np.isposinf(c.kappa)
    return {
        "q": c.q,
        "qd": c.qd,
        "u": c.u,
        "error/position_m": np.column_stack([c.position_error_m, c.e_pos]),
        "error/orientation_rad": np.column_stack([c.orientation_error_rad, c.e_ori]),
        "manipulability/position": c.w_position,
        "manipulability/orientation": c.w_orientation,
        "manipulability/full": c.w,
        "sigma_min": c.sigma[:, -1],
        "sigma": c.sigma,
        "kappa": np.where(infinite, np.nan, c.kappa),
        "lambda": c.lam,
        "flags": np.column_stack([c.saturated, c.reset, c.fallback, infinite]).astype(np.float64),
    }


_INFINITE = rr.encodings.TimeRangeBoundary.infinite()


def w_orientation_bound(nv: int) -> float:
    """An upper bound of w_orientation: J_o's columns are unit axes (or zero), so tr(J_o J_oᵀ) ≤ nv and,
    by the AM–GM inequality on its three eigenvalues, √det(J_o J_oᵀ) ≤ (nv/3)^(3/2)."""
    return (nv / 3.0) ** 1.5


def camera(plan: Plan, size_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The 3D view's eye and the point it looks at, in the base frame [m]: between the base and the goals,
    from the front right and above."""
    goals = plan.base_from_goal[:, :3, 3]
    look = 0.5 * np.array([0.0, 0.0, 0.4 * size_m]) + 0.5 * np.clip(goals.mean(axis=0), -size_m, size_m)
    return look + size_m * np.array([0.6, -0.75, 0.45]), look


def blueprint(plan: Plan, size_m: float) -> rrb.Blueprint:
    """The 3D view beside q, qd, the errors and manipulability; σ, κ, λ, the flags and u in tabs below it.

    size_m: the scene's length scale (``scene.reach_m``), for the camera.
    """
    eye, look = camera(plan, size_m)
    solid = rr.components.FillMode.Solid
    scene = rrb.Spatial3DView(
        name="robot",
        origin="/",
        contents=[
            f"/{ROBOT}/**",
            f"/{TOOL}/**",
            "/targets/**",
            "/singular/**",
            f"/{ELLIPSOID}",
            f"/{ERROR_VECTOR}",
        ],
        spatial_information=rrb.SpatialInformation(target_frame=plan.robot.base_frame, show_axes=False),
        eye_controls=rrb.EyeControls3D(position=eye, look_target=look, eye_up=(0.0, 0.0, 1.0)),
        line_grid=rrb.LineGrid3D(visible=True, spacing=0.1),
        # URDF primitives (a DH model's cylinders) are drawn as wireframes unless told otherwise.
        defaults=[rr.Cylinders3D.from_fields(fill_mode=solid), rr.Boxes3D.from_fields(fill_mode=solid)],
    )
    whole_run = rrb.TimeAxis(view_range=rr.encodings.TimeRange(start=_INFINITE, end=_INFINITE))

    def plot(**kwargs) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(axis_x=whole_run, **kwargs)

    # A legend of six joints covers a third of a small plot: q keeps it, in the corner the joints reach
    # last (they settle toward the end); qd and u share q's colours and show none.
    no_legend = rrb.PlotLegend(visible=False)
    joints = rrb.Horizontal(
        plot(name="q [rad]", origin="/q", plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.LeftBottom)),
        plot(name="qd [rad/s]", origin="/qd", plot_legend=no_legend),
    )
    others = rrb.Grid(
        plot(name="position error [m]", origin="/error/position_m"),
        plot(name="orientation error [rad]", origin="/error/orientation_rad"),
        plot(
            name="w_position, w, σ_min",
            contents=["/manipulability/position", "/manipulability/full", "/sigma_min"],
        ),
        # a fixed axis from 0 to its bound, so that a nearly constant w_orientation does not autoscale
        # into dips
        plot(
            name="w_orientation",
            origin="/manipulability/orientation",
            axis_y=rrb.ScalarAxis(range=(0.0, 1.05 * w_orientation_bound(plan.nv))),
        ),
        grid_columns=2,
    )
    plots = rrb.Vertical(joints, others, row_shares=[1.8, 2])
    details = rrb.Tabs(
        plot(name="saturated, reset, fallback, κ = ∞", origin="/flags"),
        plot(name="λ", origin="/lambda", axis_y=rrb.ScalarAxis(range=lambda_range(plan))),
        plot(name="κ", origin="/kappa"),
        plot(name="σ", origin="/sigma"),
        plot(name="u (before the limit) [rad/s]", origin="/u", plot_legend=no_legend),
        rrb.TextLogView(name="schedule", origin=f"/{EVENTS}"),
    )
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Vertical(scene, details, row_shares=[3, 1]), plots, column_shares=[1, 1]),
        rrb.TimePanel(timeline="sim_time", state="collapsed"),
        collapse_panels=True,
    )
