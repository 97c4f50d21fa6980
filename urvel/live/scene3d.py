"""The page's 3D view: the robot with its visuals, tool0, the targets and the singular frames.

The robot is drawn from Pinocchio's visual geometry of its URDF (``buildGeomFromUrdf``: meshes through
coal's loader, so the ur3/ur5/ur10 COLLADA meshes of example-robot-data load as they are, and a DH-built
model's generated URDF gives its cylinders). Every refresh places each shape at ``world_from_geometry(q)``
(``updateGeometryPlacements``): one forward-kinematics pass at 20 Hz, nothing per step. A URDF with
nothing drawable (no visuals, or meshes not found) gets a skeleton, a line from joint to joint, as in
run.rrd (urvel.recorders.rerun.scene). The goals hang off the robot's base frame, as the recordings
draw them; the colours are the recordings' too.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import trimesh
import viser

from urvel.plan import Plan
from urvel.recorders.rerun.layout import camera
from urvel.recorders.rerun.scene import SINGULAR_RGB, TARGET_RGB, TOOL_RGB, reach_m
from urvel.robots import Robot, package_share_dir
from urvel.robots.chain import chain_of
from urvel.rotations import quat_wxyz_from_matrices, quat_wxyz_from_matrix

_MESH_RGB = (190, 196, 204)  # COLLADA materials are not read: one light grey for the meshes
_SKELETON_RGB = (190, 195, 200)


def visual_geometry(robot: Robot) -> pin.GeometryModel | None:
    """The URDF's visuals as Pinocchio geometry, or None if it has none that load."""
    package_dirs = [str(package_share_dir())]
    try:
        if robot.urdf_path is not None:
            geom = pin.buildGeomFromUrdf(
                robot.model, str(robot.urdf_path), pin.VISUAL, package_dirs=package_dirs
            )
        else:
            geom = pin.buildGeomFromUrdfString(
                robot.model, robot.urdf_text, pin.VISUAL, package_dirs=package_dirs
            )
    except (ValueError, RuntimeError, OSError):  # a mesh that is not there, a format coal cannot read
        return None
    return geom if geom.ngeoms > 0 else None


def shape_mesh(obj: pin.GeometryObject) -> trimesh.Trimesh | None:
    """One geometry object's triangles in its own frame (None: a shape the page does not draw)."""
    g = obj.geometry
    kind = type(g).__name__
    if kind.startswith("BVHModel"):
        faces = np.array([[t[0], t[1], t[2]] for t in map(g.tri_indices, range(g.num_tris))], dtype=np.int32)
        return trimesh.Trimesh(np.asarray(g.vertices()) * obj.meshScale, faces, process=False)
    if kind == "Cylinder":
        return trimesh.creation.cylinder(radius=g.radius, height=2.0 * g.halfLength, sections=32)
    if kind == "Box":
        return trimesh.creation.box(extents=2.0 * np.asarray(g.halfSide))
    if kind == "Sphere":
        return trimesh.creation.icosphere(subdivisions=2, radius=g.radius)
    return None


def _rgb(obj: pin.GeometryObject) -> tuple[int, int, int]:
    if not obj.overrideMaterial:
        return _MESH_RGB
    r, g, b = (int(round(255 * c)) for c in np.clip(obj.meshColor[:3], 0.0, 1.0))
    return (r, g, b)


class RobotScene:
    """The robot, tool0 and the goals in a viser scene; ``update(q)`` moves the robot.

    The robot is a tree of frames, one per joint, each placed in its parent's by ``liMi(q)``: the shapes
    and tool0 hang off their joints with constant placements, so that a refresh sends one rotation per
    revolute joint (and a translation per prismatic one), nothing per shape.
    """

    def __init__(self, server: viser.ViserServer, plan: Plan):
        robot = self.robot = plan.robot
        model = self.model = robot.model
        self.data = model.createData()
        pin.forwardKinematics(model, self.data, plan.q0)
        size = reach_m(chain_of(model))
        scene = server.scene
        scene.set_up_direction("+z")
        scene.configure_default_lights(cast_shadow=False)  # shadows cost much, in software WebGL above all
        scene.configure_environment_map("studio", environment_intensity=0.6)
        scene.add_grid("/grid", width=2 * size, height=2 * size, cell_size=0.1, section_size=0.5)

        self.paths = ["/robot"]  # joint j's frame
        self.joints: list[viser.FrameHandle] = []
        for j in range(1, model.njoints):
            self.paths.append(f"{self.paths[model.parents[j]]}/{model.names[j]}")
            M = self.data.liMi[j]
            self.joints.append(
                scene.add_frame(self.paths[j], show_axes=False, position=M.translation, wxyz=_wxyz(M))
            )
        self.moves = np.array(
            [model.joints[j].shortname().startswith("JointModelP") for j in range(1, model.njoints)]
        )
        drawn = 0
        geom = visual_geometry(robot)
        for obj in geom.geometryObjects if geom is not None else ():
            mesh = shape_mesh(obj)
            if mesh is not None:
                scene.add_mesh_simple(
                    f"{self.paths[obj.parentJoint]}/{obj.name}", mesh.vertices, mesh.faces, color=_rgb(obj),
                    cast_shadow=False, receive_shadow=False, position=obj.placement.translation,
                    wxyz=_wxyz(obj.placement),
                )  # fmt: skip
                drawn += 1
        if not drawn:  # a skeleton: a line from every joint to each of its children
            for j in range(1, model.njoints):
                end = self.data.liMi[j].translation
                scene.add_line_segments(
                    f"{self.paths[model.parents[j]]}/bone_{model.names[j]}", np.array([[np.zeros(3), end]]),
                    _SKELETON_RGB, thickness=0.012 * size,
                )  # fmt: skip
        tool = model.frames[robot.tool_frame_id]
        path = f"{self.paths[tool.parentJoint]}/tool0"
        scene.add_frame(
            path,
            axes_length=0.1 * size,
            axes_radius=0.004 * size,
            origin_radius=0.008 * size,
            origin_color=TOOL_RGB,
            position=tool.placement.translation,
            wxyz=_wxyz(tool.placement),
        )
        scene.add_label(f"{path}/label", robot.tool_frame, font_screen_scale=0.8)

        pin.framesForwardKinematics(model, self.data, plan.q0)
        world_from_base = self.data.oMf[robot.base_frame_id].homogeneous
        eye, look = (world_from_base[:3, :3] @ p + world_from_base[:3, 3] for p in camera(plan, size))
        server.initial_camera.position, server.initial_camera.look_at = eye, look
        for name, singular, base_from_goal in zip(
            plan.goal_names, plan.goal_is_singular, plan.base_from_goal, strict=True
        ):
            T = world_from_base @ base_from_goal
            path = f"/{'singular' if singular else 'targets'}/{name}"
            scene.add_frame(
                path, axes_length=0.07 * size, axes_radius=0.003 * size,
                origin_radius=0.008 * size, origin_color=SINGULAR_RGB if singular else TARGET_RGB,
                position=T[:3, 3], wxyz=quat_wxyz_from_matrix(T[:3, :3]),
            )  # fmt: skip
            scene.add_label(f"{path}/label", name, font_screen_scale=0.8)
        self._q: np.ndarray | None = None
        self.update(plan.q0)

    def update(self, q_rad: np.ndarray) -> None:
        """Turn (and for a prismatic joint, shift) every joint to configuration q."""
        if self._q is not None and np.array_equal(q_rad, self._q):
            return  # paused, or stopped: nothing to send
        self._q = np.array(q_rad)
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q_rad)
        quats = quat_wxyz_from_matrices(np.array([data.liMi[j].rotation for j in range(1, model.njoints)]))
        for k, handle in enumerate(self.joints):
            handle.wxyz = quats[k]
            if self.moves[k]:
                handle.position = data.liMi[k + 1].translation


def _wxyz(M: pin.SE3) -> np.ndarray:
    return quat_wxyz_from_matrix(M.rotation)
