"""Forward kinematics and the tool0 frame Jacobian, with ``robots.py`` the only importer of Pinocchio.

Every pose is ``base_from_tool``: the tool frame in the robot's base frame (base_link for every UR). The
Jacobian is Pinocchio's frame Jacobian in ``LOCAL_WORLD_ALIGNED``: rows [v; ω], the linear velocity of
the tool origin and the angular velocity, in base axes.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from urvel.robots import Robot


class Kinematics:
    """Pose and Jacobian of one robot's tool frame; owns one ``pin.Data`` (one per simulated run)."""

    def __init__(self, robot: Robot):
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.tool_id = robot.tool_frame_id
        base = robot.model.frames[robot.base_frame_id].placement  # fixed to the root (checked in robots.py)
        self.base_is_world = base.isIdentity()
        self.base_from_world = base.inverse()

    def update(self, q: np.ndarray, J_out: np.ndarray, xyzquat_out: np.ndarray) -> None:
        """Write J(q) (6, nv) and the tool pose [x, y, z, qx, qy, qz, qw] (7,) into the given arrays."""
        J_out[...] = pin.computeFrameJacobian(self.model, self.data, q, self.tool_id, pin.LOCAL_WORLD_ALIGNED)
        world_from_tool = pin.updateFramePlacement(self.model, self.data, self.tool_id)
        if self.base_is_world:
            xyzquat_out[...] = pin.SE3ToXYZQUAT(world_from_tool)
        else:
            R = self.base_from_world.rotation
            J_out[:3] = R @ J_out[:3]
            J_out[3:] = R @ J_out[3:]
            xyzquat_out[...] = pin.SE3ToXYZQUAT(self.base_from_world * world_from_tool)

    def pose(self, q: np.ndarray) -> np.ndarray:
        """base_from_tool(q) as a 4x4 matrix."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return (self.base_from_world * self.data.oMf[self.tool_id]).homogeneous

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """J(q) (6, nv) in base axes."""
        J, xyzquat = np.empty((6, self.model.nv)), np.empty(7)
        self.update(np.asarray(q, dtype=float), J, xyzquat)
        return J


def quat_wxyz_from_matrix(R: np.ndarray) -> np.ndarray:
    """Unit quaternion [w, x, y, z] of a rotation matrix."""
    x, y, z, w = pin.Quaternion(np.asarray(R, dtype=float)).normalized().coeffs()
    return np.array([w, x, y, z])


def matrix_from_quat_wxyz(quat: np.ndarray) -> np.ndarray:
    w, x, y, z = (float(c) for c in quat)
    return pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()


def matrix_from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """ROS fixed axes: R = Rz(yaw)·Ry(pitch)·Rx(roll)."""
    return pin.rpy.rpyToMatrix(roll, pitch, yaw)


def matrix_from_axis_angle(axis: np.ndarray, angle_rad: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=float)
    return pin.exp3(axis / np.linalg.norm(axis) * angle_rad)


def matrix_about(axis: str, angle_rad: float) -> np.ndarray:
    """An elementary rotation about x, y or z (the exercise's trotm)."""
    return pin.utils.rotate(axis, angle_rad)


def log3(R: np.ndarray) -> np.ndarray:
    """The rotation vector of R [rad]."""
    return pin.log3(np.asarray(R, dtype=float))
