"""The robot's kinematic tree as named links, read from its Pinocchio model: the one source of /tf,
/tf_static and the animated robot in run.rrd.

Pinocchio's URDF parser gives every link a BODY frame and every fixed joint a FIXED_JOINT frame, and each
frame names the frame it hangs from (``parentFrame``); ``dh.build_dh_model`` lays its frames out the same
way. So a moving joint j joins the link its JOINT frame hangs from (the parent link) to the link that
hangs from that JOINT frame (the child link), and a FIXED_JOINT frame joins two links likewise.

For a moving joint, with ``parent`` and ``child`` the two link frames' placements in their own joints::

    parent_from_child(q) = parent⁻¹ · jointPlacements[j] · M_j(q) · child
    M_j(q) = Rot(axis, q) (revolute)  or  Trans(axis · q) (prismatic), axis in the joint frame

which ``parent_from_child`` evaluates in closed form, in numpy, for a whole chunk of q: no per-step
Pinocchio call. A fixed joint's ``parent_from_child`` is constant. Translations are in metres,
quaternions [w, x, y, z] (``urvel.rotations``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from types import SimpleNamespace

import numpy as np
import pinocchio as pin

from urvel.rotations import (
    quat_multiply,
    quat_rotate,
    quat_wxyz_from_axis_angle,
    quat_wxyz_from_matrices,
)


@dataclass(frozen=True)
class Joint:
    """One joint between two links. ``origin`` is the joint frame in the parent link, ``child_at`` the
    child link in the joint frame; at q = 0, parent_from_child = origin · child_at."""

    name: str
    kind: str  # revolute | prismatic | fixed
    parent: str  # parent link
    child: str  # child link
    origin_xyz: np.ndarray  # (3,) [m]
    origin_quat_wxyz: np.ndarray  # (4,)
    child_at_xyz: np.ndarray  # (3,) [m]
    child_at_quat_wxyz: np.ndarray  # (4,)
    axis: np.ndarray  # (3,) unit, in the joint frame; zeros when fixed
    q_index: int = -1  # its column of q; -1 when fixed

    def parent_from_child_at_zero(self) -> tuple[np.ndarray, np.ndarray]:
        """The child link in the parent link at q = 0: translation (3,) [m], quaternion (4,)."""
        xyz = self.origin_xyz + quat_rotate(self.origin_quat_wxyz, self.child_at_xyz)
        return xyz, quat_multiply(self.origin_quat_wxyz, self.child_at_quat_wxyz)


@dataclass(frozen=True)
class Chain:
    """The links of a robot and the joints between them: moving ones (in the model's joint order, so in
    q's column order), fixed ones (in frame order)."""

    root: str  # the link fixed to Pinocchio's universe
    links: tuple[str, ...]  # in frame order
    moving: tuple[Joint, ...]
    fixed: tuple[Joint, ...]

    def parent_from_child(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """parent_from_child of every moving joint, for every row of q.

        q: (n, nv) joint positions [rad or m], the model's column order (a 1-D q is one row).
        Returns translations (n, J, 3) [m] and quaternions (n, J, 4) [w, x, y, z], J = len(self.moving).
        """
        q = np.atleast_2d(np.asarray(q, dtype=float))
        c = self._constants
        # Computed joint-major, (J, n): each constant of a joint then meets a long row of its q's (numpy
        # is slow over short broadcast rows); the same operations on the same numbers, so the same bits.
        values = np.ascontiguousarray(q.T[c.q_index])  # (J, n)
        axis, prismatic = c.axis[:, None], c.prismatic[:, None]
        turn = quat_wxyz_from_axis_angle(axis, np.where(prismatic, 0.0, values))  # M_j(q)'s rotation
        quat = quat_multiply(c.origin_quat[:, None], turn)
        if c.child_at_origin and not c.prismatic.any():  # every UR arm: the translation is the origin's
            xyz = np.broadcast_to(c.origin_xyz[:, None], turn.shape[:-1] + (3,)).copy()
            return xyz.swapaxes(0, 1), quat.swapaxes(0, 1)
        joint_from_child = quat_rotate(turn, np.broadcast_to(c.child_xyz[:, None], turn.shape[:-1] + (3,)))
        joint_from_child = joint_from_child + axis * np.where(prismatic, values, 0.0)[..., None]
        xyz = c.origin_xyz[:, None] + quat_rotate(
            np.broadcast_to(c.origin_quat[:, None], turn.shape), joint_from_child
        )
        if not c.child_at_origin:
            quat = quat_multiply(quat, c.child_quat[:, None])
        return xyz.swapaxes(0, 1), quat.swapaxes(0, 1)

    @cached_property
    def _constants(self) -> SimpleNamespace:
        """The moving joints' constants stacked, (J, ...), once per chain."""
        m = self.moving

        def stack(attr: str, width: int) -> np.ndarray:
            return np.array([getattr(j, attr) for j in m], dtype=float).reshape(-1, width)

        return SimpleNamespace(
            q_index=np.array([j.q_index for j in m], dtype=np.intp),
            axis=stack("axis", 3),
            prismatic=np.array([j.kind == "prismatic" for j in m], dtype=bool),
            origin_xyz=stack("origin_xyz", 3),
            origin_quat=stack("origin_quat_wxyz", 4),
            child_xyz=stack("child_at_xyz", 3),
            child_quat=stack("child_at_quat_wxyz", 4),
            child_at_origin=all(
                not j.child_at_xyz.any() and np.array_equal(j.child_at_quat_wxyz, [1.0, 0.0, 0.0, 0.0])
                for j in m
            ),
        )


def chain_of(model: pin.Model) -> Chain:
    """The chain of a model built by Pinocchio's URDF parser or by ``dh.build_dh_model``.

    Raises ValueError for a joint that is not 1-DoF revolute or prismatic, or frames not laid out so.
    """
    frames = model.frames
    body = pin.FrameType.BODY
    child_of: dict[int, int] = {}  # a JOINT or FIXED_JOINT frame → the link frame hanging from it
    for i, f in enumerate(frames):
        if f.type == body and f.parentFrame != 0:
            child_of[f.parentFrame] = i
    roots = [f.name for f in frames if f.type == body and f.parentFrame == 0]
    if len(roots) != 1:
        raise ValueError(f"{model.name}: expected one link frame on the universe, found {roots}")

    def ends(frame_id: int, kind: str) -> tuple[str, str, pin.SE3, pin.SE3]:
        """parent link, child link, origin (the joint frame in the parent), child_at (the child in it)."""
        f = frames[frame_id]
        parent, child = frames[f.parentFrame], frames[child_of.get(frame_id, 0)]
        parent_joint = f.parentJoint if kind == "fixed" else model.parents[f.parentJoint]
        joins = parent.type == child.type == body and child.parentJoint == f.parentJoint
        if not joins or parent.parentJoint != parent_joint:
            raise ValueError(f"{model.name}: joint {f.name!r} does not join two link frames")
        if kind == "fixed":  # both link frames hang off the same Pinocchio joint
            return parent.name, child.name, parent.placement.inverse() * child.placement, pin.SE3.Identity()
        origin = parent.placement.inverse() * model.jointPlacements[f.parentJoint]
        return parent.name, child.name, origin, child.placement

    specs = []  # (name, kind, axis, q index, ends)
    for j in range(1, model.njoints):
        kind, axis = _kind_and_axis(model, j)
        frame = model.getFrameId(model.names[j], pin.FrameType.JOINT)
        specs.append((model.names[j], kind, axis, model.joints[j].idx_q, ends(frame, kind)))
    for i, f in enumerate(frames):
        if i > 0 and f.type == pin.FrameType.FIXED_JOINT:
            specs.append((f.name, "fixed", np.zeros(3), -1, ends(i, "fixed")))
    # one batched conversion: per joint, its origin's and its child_at's rotation
    quats = quat_wxyz_from_matrices(
        np.array([[e[2].rotation, e[3].rotation] for *_, e in specs]).reshape(-1, 2, 3, 3)
    )
    joints = [
        Joint(
            name, kind, parent, child, np.array(o.translation), qo, np.array(a.translation), qa, axis, q_index
        )
        for (name, kind, axis, q_index, (parent, child, o, a)), (qo, qa) in zip(specs, quats, strict=True)
    ]
    links = tuple(f.name for f in frames if f.type == body)
    moving = tuple(j for j in joints if j.kind != "fixed")
    return Chain(roots[0], links, moving, tuple(j for j in joints if j.kind == "fixed"))


def _kind_and_axis(model: pin.Model, j: int) -> tuple[str, np.ndarray]:
    """revolute or prismatic, and the unit axis in the joint frame, from the joint's motion subspace S."""
    jm = model.joints[j]
    if jm.nq != 1 or jm.nv != 1:
        raise ValueError(f"{model.name}: joint {model.names[j]!r} ({jm.shortname()}) is not 1-DoF")
    data = jm.createData()
    jm.calc(data, np.zeros(1))
    S = np.asarray(data.S, dtype=float).ravel()  # [v; ω] of a unit joint velocity
    linear, angular = S[:3], S[3:]
    if not linear.any() and angular.any():
        return "revolute", angular / np.linalg.norm(angular)
    if linear.any() and not angular.any():
        return "prismatic", linear / np.linalg.norm(linear)
    raise ValueError(
        f"{model.name}: joint {model.names[j]!r} ({jm.shortname()}) is neither revolute nor prismatic"
    )
