"""run.rrd: the Rerun recording of one run (SPEC §8), written column-wise, one chunk at a time.

What the file holds:
- 3D: the robot from its URDF (meshes embedded for ur3/ur5/ur10; the generated URDF's cylinders for a
  DH-built model), animated by one time-indexed ``Transform3D`` column per moving joint; the tool frame;
  every target and singular frame, labelled; an arrow from the tool to the active goal (e_pos); and the
  translational manipulability ellipsoid at the tool.
- Time series: q, qd and u (one entity each, one named line per joint), the position and orientation
  errors (norm and components), w_position, w_orientation, w, σ, σ_min, κ, λ, and the saturated, reset,
  fallback and κ = ∞ flags. κ is +inf where σ_min = 0; the viewer sizes a plot's y-axis from the
  minimum and maximum of its points and falls back to [-1, 1] on an infinite one, which would hide the
  whole κ curve. So the κ line has a gap there (NaN), and the flag "κ = ∞" is 1 at exactly those steps.
- Timelines ``sim_time`` (a duration, from the integer t_ns) and ``step``.
- A default blueprint: the 3D view beside the q, qd, error and manipulability plots.

Everything that changes in time goes through ``send_columns``, once per chunk. Nothing is kept across
chunks but a few cached Arrow string columns, so memory stays flat however long the run. Frames are
the URDF's link names; the tool, targets, arrow and ellipsoid hang off ``robot.base_frame``.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb

from urvel.plan import Plan
from urvel.recorders.base import commit, discard, temp_path
from urvel.recorders.links import LinkTree, Visual, parse_urdf, quat_xyzw_from_matrix
from urvel.recorders.pipe import PipedFile
from urvel.robots import package_share_dir
from urvel.scenario import dump
from urvel.streams import Chunk, Final, concat

APPLICATION_ID = "urvel"
VIEWER_ROOT = "tf#/"  # the viewer's root frame; the URDF's root link is attached to it
ELLIPSOID_SCALE_M = 0.15  # ellipsoid half-size per singular value of J_p [m per (m/s)/(rad/s)]
SEND_STEPS = 5000  # samples per send_columns batch (see RerunRecorder.write)
ELLIPSOID_PERIOD_S = 0.02  # the ellipsoid is drawn at 50 Hz of sim time (its eigh costs ~2 µs a sample)

_TARGET_RGB = (0, 170, 90)
_SINGULAR_RGB = (220, 60, 60)
_TOOL_RGB = (255, 200, 0)
_ELLIPSOID_RGB = (255, 140, 0)
_ERROR_RGB = (255, 90, 200)

_XYZ = ("x", "y", "z")
_INFINITE = rr.encodings.TimeRangeBoundary.infinite()


def series_names(joint_names: list[str]) -> dict[str, list[str]]:
    """The plotted entities and the name of each of their lines, in column order."""
    return {
        "q": joint_names,
        "qd": joint_names,
        "u": joint_names,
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


def series_values(c: Chunk) -> dict[str, np.ndarray]:
    """The values of ``series_names``' entities for one chunk: (n,) or (n, k) arrays.

    κ = ∞ (σ_min = 0) is a gap (NaN) in the κ line, which keeps its y-axis sized to the finite values,
    and 1 in the "κ = ∞" flag (see the module docstring).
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


def recording_id(plan: Plan) -> str:
    """``<scenario name>-<16 hex digits of sha256(resolved scenario)>``.

    The same scenario gives the same id (reproducible runs); sweep variants differ in their resolved
    scenario, so each gets its own.
    """
    digest = hashlib.sha256(dump(plan.scenario).encode()).hexdigest()[:16]
    return f"{plan.scenario.name}-{digest}"


class RerunRecorder:
    """Writes ``path`` (a .rrd) under a temp name, chunk by chunk; ``close`` renames it."""

    def __init__(self, plan: Plan, path: Path):
        self.plan, self.path, self.tmp = plan, Path(path), temp_path(Path(path))
        self.robot = plan.robot
        self.base = plan.robot.base_frame
        self.tree = parse_urdf(plan.robot.urdf_text)
        self.joint_names = list(plan.robot.joint_names)
        self.ellipsoid_every = max(1, round(ELLIPSOID_PERIOD_S / plan.dt_s))
        self._frame_columns: dict[tuple[str, int], pa.Array] = {}
        self._pending: list[Chunk] = []  # chunks not yet sent (see write)
        self._pending_steps = 0
        self.rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id(plan))
        self._pipe = PipedFile(self.tmp)  # the SDK writes through it: see urvel/recorders/pipe.py
        self.rec.save(self._pipe.fifo, default_blueprint=blueprint(plan, self.tree))
        self.rec.send_recording_name(plan.scenario.name)
        self._log_scene()
        colors = series_colors(self.joint_names)
        for path, names in series_names(self.joint_names).items():
            self.rec.log(path, rr.SeriesLines(names=names, colors=colors[path]), static=True)
        self._log_events()

    # --- static content -------------------------------------------------------------------------------

    def _log_scene(self) -> None:
        rec, tree, base = self.rec, self.tree, self.base
        size = reach_m(tree)
        rec.log(
            "transforms/root", rr.Transform3D(parent_frame=VIEWER_ROOT, child_frame=tree.root), static=True
        )
        for j in tree.fixed:
            rec.log(
                f"transforms/fixed/{j.name}", _transform(j.xyz, j.quat_xyzw, j.parent, j.child), static=True
            )
        self._log_urdf_visuals()

        rec.log(
            "tool",
            rr.TransformAxes3D(0.1 * size),
            rr.Points3D([[0, 0, 0]], radii=0.004 * size, colors=[_TOOL_RGB], labels=[self.robot.tool_frame]),
            static=True,
        )
        wireframe = rr.components.FillMode.MajorWireframe
        rec.log(
            "ellipsoid",
            rr.CoordinateFrame(base),
            rr.Ellipsoids3D.from_fields(colors=[_ELLIPSOID_RGB], fill_mode=wireframe),
            static=True,
        )
        rec.log(
            "error_vector",
            rr.CoordinateFrame(base),
            rr.Arrows3D.from_fields(colors=[_ERROR_RGB], radii=0.003 * size),
            static=True,
        )
        plan = self.plan
        for name, singular, T in zip(
            plan.goal_names, plan.goal_is_singular, plan.base_from_goal, strict=True
        ):
            group, rgb = ("singular", _SINGULAR_RGB) if singular else ("targets", _TARGET_RGB)
            rec.log(
                f"{group}/{name}",
                _transform(T[:3, 3], quat_xyzw_from_matrix(T[:3, :3]), base),
                rr.TransformAxes3D(0.07 * size),
                rr.Points3D([[0, 0, 0]], radii=0.006 * size, colors=[rgb], labels=[name]),
                static=True,
            )

    def _log_urdf_visuals(self) -> None:
        """The URDF's visuals (meshes embedded, or a generated URDF's cylinders), no collision shapes.

        ``package://`` mesh URIs resolve through ROS_PACKAGE_PATH / AMENT_PREFIX_PATH when the URDF is
        loaded, so both are pointed at example-robot-data's share folder first. The joints are not taken
        from Rerun's loader: it logs the moving ones as static at q = 0, which the animation cannot
        override; the fixed ones come from our own parse (``_log_scene``).
        """
        share = package_share_dir()
        for var, value in (("ROS_PACKAGE_PATH", share), ("AMENT_PREFIX_PATH", share.parent)):
            paths = [p for p in os.environ.get(var, "").split(os.pathsep) if p]
            if str(value) not in paths:
                os.environ[var] = os.pathsep.join([str(value), *paths])
        with tempfile.TemporaryDirectory(prefix="urvel-urdf-") as folder:
            urdf_path = self.robot.urdf_path
            if urdf_path is None:  # a DH-built model: write its generated URDF
                urdf_path = Path(folder) / f"{self.robot.name}.urdf"
                urdf_path.write_text(self.robot.urdf_text)
            urdf = rr.urdf.UrdfTree.from_file_path(urdf_path, entity_path_prefix="robot")
            chunks = urdf.stream(include_joint_transforms=False).drop(
                content=f"/robot/{urdf.name}/collision_geometries/**"
            )
            rr.send_chunks(chunks, recording=self.rec)
        if not any(_drawable(v, self.robot.urdf_path) for v in self.tree.visuals):
            self._log_skeleton()

    def _log_skeleton(self) -> None:
        """For a URDF with nothing to draw (no visuals, or meshes not found): a line along every joint
        offset and a sphere at every moving joint, so the robot is never missing from the scene."""
        size = reach_m(self.tree)
        for link in self.tree.links:
            offsets = [j.xyz for j in (*self.tree.moving, *self.tree.fixed) if j.parent == link]
            if offsets:
                strips = [[np.zeros(3), xyz] for xyz in offsets]
                lines = rr.LineStrips3D(strips, radii=0.012 * size, colors=[(190, 195, 200)])
                self.rec.log(f"robot/skeleton/{link}", rr.CoordinateFrame(link), lines, static=True)
        for j in self.tree.moving:
            joint = rr.Points3D([[0, 0, 0]], radii=0.025 * size, colors=[(50, 115, 200)])
            self.rec.log(f"robot/skeleton/joints/{j.name}", rr.CoordinateFrame(j.child), joint, static=True)

    def _log_events(self) -> None:
        """The schedule's switches as a text log, at the step where each applies."""
        from urvel.streams import t_ns

        rows = []
        for ev in self.plan.events:
            what = []
            if ev.goal is not None:
                what.append(f"target → {self.plan.goal_names[ev.goal]}")
            if ev.lam is not None:
                what.append(f"λ = {ev.lam:g}")
            if ev.K_position is not None:
                what.append("weights changed")
            if ev.reset is not None:
                what.append(f"reset {'on' if ev.reset else 'off'}")
            rows.append((ev.step, ", ".join(what)))
        if rows:
            steps = np.array([s for s, _ in rows], dtype=np.int64)
            self.rec.send_columns(
                "events",
                time_columns(steps, t_ns(steps, self.plan.dt_s)),
                rr.TextLog.columns(text=[text for _, text in rows], level=["INFO"] * len(rows)),
            )

    # --- per chunk ------------------------------------------------------------------------------------

    def write(self, c: Chunk) -> None:
        """Buffer chunks up to SEND_STEPS samples, then send them: each send_columns call costs about
        0.3 ms whatever its length, and a write sends some 20 of them (5 µs a step at 1000-step chunks,
        under 1 µs at 5000, measured)."""
        self._pipe.check()  # a failed write (full disk) stops the run now, not at close
        self._pending.append(c)
        self._pending_steps += len(c)
        if self._pending_steps >= SEND_STEPS:
            self._send_pending()

    def _send_pending(self) -> None:
        if self._pending:
            self._send(self._pending[0] if len(self._pending) == 1 else concat(self._pending))
        self._pending, self._pending_steps = [], 0

    def _send(self, c: Chunk) -> None:
        send, frames, n = self.rec.send_columns, self._frame_column, len(c)
        idx = time_columns(c.step, c.t_ns)

        xyz, quat = self.tree.joint_transforms(c.q, self.joint_names)
        for i, j in enumerate(self.tree.moving):
            columns = rr.Transform3D.columns(
                translation=xyz[:, i],
                quaternion=quat[:, i],
                parent_frame=frames(j.parent, n),
                child_frame=frames(j.child, n),
            )
            send(f"transforms/joints/{j.name}", idx, columns)
        tool_xyz, tool_xyzw = c.tool_xyzquat[:, :3], c.tool_xyzquat[:, 3:]
        send(
            "tool",
            idx,
            rr.Transform3D.columns(
                translation=tool_xyz, quaternion=tool_xyzw, parent_frame=frames(self.base, n)
            ),
        )
        send("error_vector", idx, rr.Arrows3D.columns(origins=tool_xyz, vectors=c.e_pos))
        every = np.flatnonzero(c.step % self.ellipsoid_every == 0)
        if every.size:
            axes_xyzw, sigma = manipulability_ellipsoid(c.J[every])
            columns = rr.Ellipsoids3D.columns(
                centers=tool_xyz[every], quaternions=axes_xyzw, half_sizes=ELLIPSOID_SCALE_M * sigma
            )
            send("ellipsoid", time_columns(c.step[every], c.t_ns[every]), columns)

        for path, values in series_values(c).items():
            send(path, idx, rr.Scalars.columns(scalars=values))

    def _frame_column(self, frame: str, n: int) -> pa.Array:
        """A frame name repeated n times, as one Arrow array, built once (from a list it costs 0.15 µs a row).

        Each Transform3D row carries its frame names: logged once as static instead, the joints did not
        animate in the 0.41 viewer.
        """
        key = (frame, n)
        if key not in self._frame_columns:
            self._frame_columns[key] = pa.array([frame] * n, type=pa.utf8())
        return self._frame_columns[key]

    def close(self, final: Final | None) -> None:
        """Flush, close the file and move it to its final name (an interrupted run's file is valid too)."""
        self._send_pending()
        self.rec.flush()
        self.rec.disconnect()
        self._pipe.close()  # raises the OSError of a failed write (a full disk)
        commit(self.tmp, self.path)

    def abort(self) -> None:
        self.rec.disconnect()
        self._pipe.abort()
        discard(self.tmp)


# --- pieces --------------------------------------------------------------------------------------------


def time_columns(step: np.ndarray, t_ns: np.ndarray) -> list[rr.TimeColumn]:
    """``sim_time`` from integer nanoseconds (float seconds would truncate: 2.05 s → 2.049999999 s), ``step``."""
    return [
        rr.TimeColumn("sim_time", duration=np.asarray(t_ns, dtype=np.int64).astype("timedelta64[ns]")),
        rr.TimeColumn("step", sequence=step),
    ]


def _transform(
    xyz: np.ndarray, quat_xyzw: np.ndarray, parent: str, child: str | None = None
) -> rr.Transform3D:
    return rr.Transform3D(
        translation=xyz, quaternion=rr.Quaternion(xyzw=quat_xyzw), parent_frame=parent, child_frame=child
    )


def manipulability_ellipsoid(J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Axes and half-sizes of the translational manipulability ellipsoid, for every row of J.

    J: (n, 6, nv), rows [v; ω]. The ellipsoid {J_p q̇ : ‖q̇‖ ≤ 1} has the left singular vectors of J_p as
    its axes and the singular values σ as its half-sizes; they are computed here as the eigenvectors of
    J_p J_pᵀ and √eig (the same numbers, at half the cost of a batched SVD).
    Returns xyzw quaternions (n, 4) of the right-handed axes, and σ (n, 3) [m/s per rad/s], ascending.
    """
    Jp = J[:, :3, :]
    eigval, U = np.linalg.eigh(Jp @ np.swapaxes(Jp, 1, 2))
    U[np.linalg.det(U) < 0, :, 2] *= -1.0  # a rotation, not a reflection
    return quat_xyzw_from_matrix(U), np.sqrt(np.clip(eigval, 0.0, None))


def _drawable(visual: Visual, urdf_path: Path | None) -> bool:
    """Whether Rerun's URDF loader can draw this visual: a primitive, or a mesh file that exists."""
    if visual.kind != "mesh":
        return True
    name = visual.mesh or ""
    if name.startswith("package://"):
        package_path = os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep)
        return any((Path(root) / name.removeprefix("package://")).is_file() for root in package_path if root)
    name = name.removeprefix("file://")
    return (
        Path(name) if Path(name).is_absolute() or urdf_path is None else urdf_path.parent / name
    ).is_file()


def reach_m(tree: LinkTree) -> float:
    """A length scale for the scene: the summed joint offsets of the URDF [m] (about 1.5× the reach)."""
    total = sum(float(np.linalg.norm(j.xyz)) for j in (*tree.moving, *tree.fixed))
    return total if total > 0.05 else 1.0


def blueprint(plan: Plan, tree: LinkTree) -> rrb.Blueprint:
    """The 3D view beside q, qd, the errors and manipulability; σ, κ, λ, the flags and u in tabs below it."""
    size = reach_m(tree)
    goals = plan.base_from_goal[:, :3, 3]
    look = 0.5 * np.array([0.0, 0.0, 0.4 * size]) + 0.5 * np.clip(goals.mean(axis=0), -size, size)
    solid = rr.components.FillMode.Solid
    scene = rrb.Spatial3DView(
        name="robot",
        origin="/",
        contents=["/robot/**", "/tool/**", "/targets/**", "/singular/**", "/ellipsoid", "/error_vector"],
        spatial_information=rrb.SpatialInformation(target_frame=plan.robot.base_frame, show_axes=False),
        eye_controls=rrb.EyeControls3D(
            position=look + size * np.array([0.6, -0.75, 0.45]), look_target=look, eye_up=(0.0, 0.0, 1.0)
        ),
        line_grid=rrb.LineGrid3D(visible=True, spacing=0.1),
        # URDF primitives (a DH model's cylinders) are drawn as wireframes unless told otherwise.
        defaults=[rr.Cylinders3D.from_fields(fill_mode=solid), rr.Boxes3D.from_fields(fill_mode=solid)],
    )
    whole_run = rrb.TimeAxis(view_range=rr.encodings.TimeRange(start=_INFINITE, end=_INFINITE))

    def plot(**kwargs) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(axis_x=whole_run, **kwargs)

    plots = rrb.Grid(
        plot(name="q [rad]", origin="/q"),
        plot(name="qd [rad/s]", origin="/qd"),
        plot(name="position error [m]", origin="/error/position_m"),
        plot(name="orientation error [rad]", origin="/error/orientation_rad"),
        plot(
            name="w_position, w, σ_min",
            contents=["/manipulability/position", "/manipulability/full", "/sigma_min"],
        ),
        # J_o's columns are unit axes (or zero), so tr(J_o J_oᵀ) ≤ nv and √det ≤ (nv/3)^(3/2): a fixed
        # axis from 0 to that bound, so that a nearly constant w_orientation does not autoscale into dips.
        plot(
            name="w_orientation",
            origin="/manipulability/orientation",
            axis_y=rrb.ScalarAxis(range=(0.0, 1.05 * (plan.nv / 3.0) ** 1.5)),
        ),
        grid_columns=2,
    )
    details = rrb.Tabs(
        plot(name="saturated, reset, fallback, κ = ∞", origin="/flags"),
        plot(name="λ", origin="/lambda"),
        plot(name="κ", origin="/kappa"),
        plot(name="σ", origin="/sigma"),
        plot(name="u (before the limit) [rad/s]", origin="/u"),
        rrb.TextLogView(name="schedule", origin="/events"),
    )
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Vertical(scene, details, row_shares=[3, 1]), plots, column_shares=[1, 1]),
        rrb.TimePanel(timeline="sim_time", state="collapsed"),
        collapse_panels=True,
    )


def view(path: Path) -> int:
    """Open a .rrd in the Rerun viewer that rerun-sdk ships (the ``rerun`` of this environment)."""
    return subprocess.call([sys.executable, "-m", "rerun_cli", str(path)])
