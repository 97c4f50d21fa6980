"""Forward kinematics and the tool frame Jacobian (rotation conversions: ``urvel.rotations``).

Every pose is ``base_from_tool``: the tool frame in the robot's base frame (base_link for every UR). The
Jacobian is Pinocchio's frame Jacobian in ``LOCAL_WORLD_ALIGNED``: rows [v; ω], the linear velocity of
the tool origin and the angular velocity, in base axes.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from urvel.robots import Robot
from urvel.rotations import (  # noqa: F401  their home is urvel.rotations; kept importable from here
    log3,
    matrix_about,
    matrix_from_axis_angle,
    matrix_from_quat_wxyz,
    matrix_from_rpy,
    quat_wxyz_from_matrix,
)

# Pinocchio's 1-DoF revolute joint models: about x, y, z, an unaligned axis, and their unbounded forms.
_REVOLUTE = re.compile(r"JointModel(R[XYZ]|RUB[XYZ]|RevoluteUnaligned|RevoluteUnboundedUnaligned)$")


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
        self._update = self.updater()

    def update(self, q: np.ndarray, J_out: np.ndarray, xyzquat_out: np.ndarray) -> None:
        """Write J(q) (6, nv) and the tool pose [x, y, z, qx, qy, qz, qw] (7,) into the given arrays."""
        J_out[...], xyzquat_out[...] = self._update(q)

    def updater(self) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
        """The hot-loop form of ``update``: a closure q ↦ (J (6, nv), tool pose (7,)), both new arrays.

        Everything it needs is bound once, so a call costs the two Pinocchio calls and little more.
        """
        model, data, tool_id, rf = self.model, self.data, self.tool_id, pin.LOCAL_WORLD_ALIGNED
        jacobian, placement, xyzquat = pin.computeFrameJacobian, pin.updateFramePlacement, pin.SE3ToXYZQUAT
        if self.base_is_world:

            def update(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
                J = jacobian(model, data, q, tool_id, rf)  # also runs the forward kinematics
                return J, xyzquat(placement(model, data, tool_id))

            return update
        base_from_world = self.base_from_world
        R = base_from_world.rotation

        def update_in_base(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            J = jacobian(model, data, q, tool_id, rf)
            J = np.concatenate([R @ J[:3], R @ J[3:]])
            return J, xyzquat(base_from_world * placement(model, data, tool_id))

        return update_in_base

    def jacobian_frobenius_bound(self) -> float:
        """An upper bound of ‖J(q)‖²_F over every configuration (inf if none is known).

        A revolute column is [ω × (p_tool − p_joint); ω] with ‖ω‖ = 1, and ‖p_tool − p_joint‖ is at most the
        sum of the placement offsets down the chain. Joints off the tool's chain give zero columns.
        """
        model = self.model
        chain = []
        j = model.frames[self.tool_id].parentJoint
        while j > 0:
            chain.append(j)
            j = model.parents[j]
        reach = float(np.linalg.norm(model.frames[self.tool_id].placement.translation))
        bound = 0.0
        for j in chain:  # tool side first
            if not _REVOLUTE.match(model.joints[j].shortname()):
                return math.inf
            bound += 1.0 + reach * reach
            reach += float(np.linalg.norm(model.jointPlacements[j].translation))
        return bound

    def pose(self, q: np.ndarray) -> np.ndarray:
        """base_from_tool(q) as a 4x4 matrix."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return (self.base_from_world * self.data.oMf[self.tool_id]).homogeneous

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """J(q) (6, nv) in base axes."""
        J, xyzquat = np.empty((6, self.model.nv)), np.empty(7)
        self.update(np.asarray(q, dtype=float), J, xyzquat)
        return J


def seeded_configurations(lower: np.ndarray, upper: np.ndarray, count: int, seed: int = 0) -> np.ndarray:
    """(count, nv) configurations [rad] drawn uniformly within the limits, each clipped to ±π (a joint
    without limits is drawn over one turn); the same seed gives the same draws."""
    lo, hi = np.maximum(lower, -np.pi), np.minimum(upper, np.pi)
    return np.random.default_rng(seed).uniform(lo, hi, (count, len(lo)))
