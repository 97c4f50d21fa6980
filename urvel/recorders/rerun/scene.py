"""What run.rrd holds once (static): the robot, its fixed joints, the tool frame, every target and
singular frame (labelled above it, on a leader line), the styles of the ellipsoid and error arrow, the plotted lines' names and
colours, and the schedule's switches as a text log.

The robot is drawn from its URDF (meshes embedded for ur3/ur5/ur10; a DH-built model's generated URDF
gives cylinders) by Rerun's URDF loader, without its joint transforms: the loader logs the moving ones as
static at q = 0, which the animation could not override. Every joint transform comes from the robot's
chain (``urvel.robots.chain``) instead. A URDF with nothing drawable gets a skeleton.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr

from urvel.plan import Plan
from urvel.recorders.rerun import layout
from urvel.robots import Robot, package_share_dir
from urvel.robots.chain import Chain
from urvel.robots.urdf_xml import Visual, parse_urdf
from urvel.rotations import quat_wxyz_from_matrices, xyzw_from_wxyz

TARGET_RGB = (0, 170, 90)
SINGULAR_RGB = (220, 60, 60)
TOOL_RGB = (255, 200, 0)
ELLIPSOID_RGB = (255, 140, 0)
ERROR_RGB = (255, 90, 200)


# Goal labels: each sits LABEL_LIFT·size above its frame; a goal within LABEL_NEAR·size of one already
# placed goes LABEL_STEP·size higher, so nearby names (singular_2 beside target_3) do not overlap.
LABEL_LIFT, LABEL_STEP, LABEL_NEAR = 0.09, 0.07, 0.3


def label_heights_m(positions_m: np.ndarray, size_m: float) -> np.ndarray:
    """How far above each goal its label sits [m]: the lowest level that no goal within LABEL_NEAR·size
    before it uses."""
    levels: list[int] = []
    for i, p in enumerate(positions_m):
        near = np.linalg.norm(positions_m[:i] - p, axis=1) < LABEL_NEAR * size_m
        used = {levels[j] for j in np.flatnonzero(near)}
        levels.append(next(k for k in range(len(positions_m) + 1) if k not in used))
    return size_m * (LABEL_LIFT + LABEL_STEP * np.asarray(levels, dtype=float))


def reach_m(chain: Chain) -> float:
    """A length scale for the scene: the summed joint offsets [m] (about 1.5× the reach)."""
    total = sum(
        float(np.linalg.norm(j.parent_from_child_at_zero()[0])) for j in (*chain.moving, *chain.fixed)
    )
    return total if total > 0.05 else 1.0


def transform(
    xyz: np.ndarray, quat_wxyz: np.ndarray, parent: str, child: str | None = None
) -> rr.Transform3D:
    """child (or the entity) at xyz [m], quat_wxyz in parent."""
    quat = rr.Quaternion(xyzw=xyzw_from_wxyz(quat_wxyz))
    return rr.Transform3D(translation=xyz, quaternion=quat, parent_frame=parent, child_frame=child)


def log_scene(rec: rr.RecordingStream, plan: Plan, chain: Chain) -> None:
    """Everything static: the robot, the tool, the goals, the ellipsoid and arrow styles, the series
    lines and the schedule."""
    robot, base, size = plan.robot, plan.robot.base_frame, reach_m(chain)
    rec.log(
        layout.ROOT_TRANSFORM,
        rr.Transform3D(parent_frame=layout.VIEWER_ROOT, child_frame=chain.root),
        static=True,
    )
    for j in chain.fixed:
        rec.log(
            layout.fixed_entity(j.name),
            transform(*j.parent_from_child_at_zero(), j.parent, j.child),
            static=True,
        )
    _log_urdf_visuals(rec, robot)
    if not any(_drawable(v, robot.urdf_path) for v in parse_urdf(robot.urdf_text).visuals):
        _log_skeleton(rec, chain, size)

    rec.log(
        layout.TOOL,
        rr.TransformAxes3D(0.1 * size),
        rr.Points3D([[0, 0, 0]], radii=0.004 * size, colors=[TOOL_RGB], labels=[robot.tool_frame]),
        static=True,
    )
    wireframe = rr.components.FillMode.MajorWireframe
    rec.log(
        layout.ELLIPSOID,
        rr.CoordinateFrame(base),
        rr.Ellipsoids3D.from_fields(colors=[ELLIPSOID_RGB], fill_mode=wireframe),
        static=True,
    )
    rec.log(
        layout.ERROR_VECTOR,
        rr.CoordinateFrame(base),
        rr.Arrows3D.from_fields(colors=[ERROR_RGB], radii=0.003 * size),
        static=True,
    )
    quats = quat_wxyz_from_matrices(plan.base_from_goal[:, :3, :3])
    heights = label_heights_m(plan.base_from_goal[:, :3, 3], size)
    for name, singular, T, quat, height in zip(
        plan.goal_names, plan.goal_is_singular, plan.base_from_goal, quats, heights, strict=True
    ):
        rgb = SINGULAR_RGB if singular else TARGET_RGB
        rec.log(
            layout.goal_entity(name, singular),
            transform(T[:3, 3], quat, base),
            rr.TransformAxes3D(0.07 * size),
            rr.Points3D([[0, 0, 0]], radii=0.006 * size, colors=[rgb]),
            static=True,
        )
        anchor = T[:3, :3].T @ np.array([0.0, 0.0, height])  # straight up in base_link, in the goal's axes
        rec.log(
            layout.goal_label_entity(name, singular),
            rr.Points3D([anchor], radii=0.002 * size, colors=[rgb], labels=[name]),
            rr.LineStrips3D([[np.zeros(3), anchor]], radii=0.0015 * size, colors=[rgb]),
            static=True,
        )

    joints = list(robot.joint_names)
    colors = layout.series_colors(joints)
    for path, names in layout.series_names(joints).items():
        rec.log(path, rr.SeriesLines(names=names, colors=colors[path]), static=True)


def _log_urdf_visuals(rec: rr.RecordingStream, robot: Robot) -> None:
    """The URDF's visuals (meshes embedded, or a generated URDF's cylinders), no collision shapes.

    ``package://`` mesh URIs resolve through ROS_PACKAGE_PATH / AMENT_PREFIX_PATH when the URDF is
    loaded, so both are pointed at example-robot-data's share folder first.
    """
    share = package_share_dir()
    for var, value in (("ROS_PACKAGE_PATH", share), ("AMENT_PREFIX_PATH", share.parent)):
        paths = [p for p in os.environ.get(var, "").split(os.pathsep) if p]
        if str(value) not in paths:
            os.environ[var] = os.pathsep.join([str(value), *paths])
    with tempfile.TemporaryDirectory(prefix="urvel-urdf-") as folder:
        urdf_path = robot.urdf_path
        if urdf_path is None:  # a DH-built model: write its generated URDF
            urdf_path = Path(folder) / f"{robot.name}.urdf"
            urdf_path.write_text(robot.urdf_text)
        urdf = rr.urdf.UrdfTree.from_file_path(urdf_path, entity_path_prefix=layout.ROBOT)
        chunks = urdf.stream(include_joint_transforms=False).drop(
            content=f"/{layout.ROBOT}/{urdf.name}/collision_geometries/**"
        )
        rr.send_chunks(chunks, recording=rec)


def _log_skeleton(rec: rr.RecordingStream, chain: Chain, size: float) -> None:
    """For a URDF with nothing to draw (no visuals, or meshes not found): a line along every joint
    offset and a sphere at every moving joint, so the robot is never missing from the scene."""
    joints = (*chain.moving, *chain.fixed)
    for link in chain.links:
        offsets = [j.parent_from_child_at_zero()[0] for j in joints if j.parent == link]
        if offsets:
            strips = [[np.zeros(3), xyz] for xyz in offsets]
            lines = rr.LineStrips3D(strips, radii=0.012 * size, colors=[(190, 195, 200)])
            rec.log(f"{layout.ROBOT}/skeleton/{link}", rr.CoordinateFrame(link), lines, static=True)
    for j in chain.moving:
        joint = rr.Points3D([[0, 0, 0]], radii=0.025 * size, colors=[(50, 115, 200)])
        rec.log(f"{layout.ROBOT}/skeleton/joints/{j.name}", rr.CoordinateFrame(j.child), joint, static=True)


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


def log_events(rec: rr.RecordingStream, plan: Plan) -> None:
    """The schedule's switches as a text log, at the step where each applies (logged when the run ends,
    once its schedule is final: a live session's grows as it goes). Each line names what its switch sets,
    in this order: target, λ, weights, reset, velocity limit."""
    from urvel.streams import t_ns

    if not plan.events:
        return
    steps, goals, lams, K_positions, _, resets, scales = zip(*plan.events, strict=True)
    lam_words = {lam: f"λ = {lam:g}" for lam in set(lams) - {None} if lam}  # 0.0, -0.0: "0", "-0"
    targets = [f"target → {name}" for name in plan.goal_names]
    words = (  # each column's word per switch, None where the column's value is None
        [None if g is None else targets[g] for g in goals],
        [None if lam is None else lam_words[lam] if lam else f"λ = {lam:g}" for lam in lams],
        [None if K is None else "weights changed" for K in K_positions],
        [None if r is None else "reset on" if r else "reset off" for r in resets],
        [None if s is None else "velocity limit: scale" if s else "velocity limit: clip" for s in scales],
    )
    texts = words[0]
    for column in words[1:]:
        if column.count(None) < len(column):  # a column that no switch sets is passed over
            texts = [
                b if a is None else a if b is None else f"{a}, {b}"
                for a, b in zip(texts, column, strict=True)
            ]
    step = np.array(steps, dtype=np.int64)
    rec.send_columns(
        layout.EVENTS,
        layout.time_columns(step, t_ns(step, plan.dt_s)),
        # as Arrow strings already: from a list, Rerun copies each string in Python first
        rr.TextLog.columns(text=pa.array(texts, type=pa.utf8()), level=pa.array(["INFO"] * len(texts))),
    )
