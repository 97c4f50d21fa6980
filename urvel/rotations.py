"""Every rotation conversion and quaternion operation urvel uses.

Inside urvel a quaternion is ``[w, x, y, z]`` (scalar first), unit, and rotates child vectors into the
parent frame: ``matrices_from_quat_wxyz(q)`` is the rotation of ``parent_from_child``. The formats that
write ``[x, y, z, w]`` (ROS messages, Rerun, Pinocchio's ``XYZQUAT`` = x y z qx qy qz qw) are met only
through ``xyzw_from_wxyz`` and ``wxyz_from_xyzw``, where a file or Pinocchio asks for that order.

Two kinds of function:
- one rotation at a time, through Pinocchio (Eigen): the scenario's goals are built with these, and their
  bits feed the controller, so they stay Pinocchio's arithmetic;
- numpy over any leading axes, ``(..., 4)`` quaternions and ``(..., 3, 3)`` matrices: the recordings'
  per-step transforms and the kinematic chain (``urvel/robots/chain.py``). These never call Pinocchio.

Angles are in radians; rpy is the URDF/ROS fixed-axis convention R = Rz(yaw)·Ry(pitch)·Rx(roll).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

# --- one rotation, through Pinocchio ------------------------------------------------------------------


def quat_wxyz_from_matrix(R: np.ndarray) -> np.ndarray:
    """The unit quaternion [w, x, y, z] of one rotation matrix, as Pinocchio computes it (any sign of w)."""
    return wxyz_from_xyzw(pin.Quaternion(np.asarray(R, dtype=float)).normalized().coeffs())


def matrix_from_quat_wxyz(quat: np.ndarray) -> np.ndarray:
    """The rotation matrix of one quaternion [w, x, y, z] (normalized first)."""
    w, x, y, z = (float(c) for c in quat)
    return pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()


def matrix_from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """ROS fixed axes [rad]: R = Rz(yaw)·Ry(pitch)·Rx(roll)."""
    return pin.rpy.rpyToMatrix(roll, pitch, yaw)


def rpy_from_matrix(R: np.ndarray) -> np.ndarray:
    """[roll, pitch, yaw] [rad] of a rotation matrix, pitch in [-π/2, π/2] (the inverse of matrix_from_rpy)."""
    return pin.rpy.matrixToRpy(np.asarray(R, dtype=float))


def matrix_from_axis_angle(axis: np.ndarray, angle_rad: float) -> np.ndarray:
    """The rotation by angle_rad about axis (any length but zero)."""
    axis = np.asarray(axis, dtype=float)
    return pin.exp3(axis / np.linalg.norm(axis) * angle_rad)


def matrix_about(axis: str, angle_rad: float) -> np.ndarray:
    """An elementary rotation about ``"x"``, ``"y"`` or ``"z"`` (the exercise's trotm)."""
    return pin.utils.rotate(axis, angle_rad)


def log3(R: np.ndarray) -> np.ndarray:
    """The rotation vector of R [rad]: axis·angle, angle in [0, π]."""
    return pin.log3(np.asarray(R, dtype=float))


# --- the two orders -----------------------------------------------------------------------------------


def xyzw_from_wxyz(quat_wxyz: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """[x, y, z, w] from [w, x, y, z], over leading axes: for ROS, Rerun and XYZQUAT.

    out: where to write it (e.g. the last 4 columns of a pose array); a new array by default.
    """
    quat_wxyz = np.asarray(quat_wxyz, dtype=float)
    out = np.empty_like(quat_wxyz) if out is None else out
    out[..., :3], out[..., 3] = quat_wxyz[..., 1:], quat_wxyz[..., 0]
    return out


def wxyz_from_xyzw(quat_xyzw: np.ndarray) -> np.ndarray:
    """[w, x, y, z] from [x, y, z, w] (ROS, Rerun, Pinocchio's coeffs and XYZQUAT), over leading axes."""
    quat_xyzw = np.asarray(quat_xyzw, dtype=float)
    out = np.empty_like(quat_xyzw)
    out[..., 0], out[..., 1:] = quat_xyzw[..., 3], quat_xyzw[..., :3]
    return out


# --- numpy, over leading axes -------------------------------------------------------------------------


def positive_w(quat_wxyz: np.ndarray) -> np.ndarray:
    """The same rotations with w ≥ 0 (q and −q are one rotation), over leading axes."""
    quat_wxyz = np.asarray(quat_wxyz, dtype=float)
    return quat_wxyz * np.where(quat_wxyz[..., :1] < 0, -1.0, 1.0)


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The Hamilton product a ⊗ b (the rotation b, then a: parent_from_child = a ⊗ b for a = parent_from_mid,
    b = mid_from_child), broadcast over leading axes.

    w = a_w b_w − a_v·b_v and v = a_w b_v + b_w a_v + a_v × b_v, one component array at a time: the
    operations, in the order, of ``np.sum`` (from 0.0, left to right) and ``np.cross`` (a₁b₂ − a₂b₁, …),
    so the bits of that textbook form (tests/test_rotations.py), at a tenth of its time (numpy's loops
    over a length-3 last axis are slow).
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    aw, ax, ay, az = (a[..., i] for i in range(4))
    bw, bx, by, bz = (b[..., i] for i in range(4))
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = aw * bw - (((0.0 + ax * bx) + ay * by) + az * bz)
    out[..., 1] = (aw * bx + bw * ax) + (ay * bz - az * by)
    out[..., 2] = (aw * by + bw * ay) + (az * bx - ax * bz)
    out[..., 3] = (aw * bz + bw * az) + (ax * by - ay * bx)
    return out


def quat_rotate(quat_wxyz: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Vectors v (..., 3) rotated by unit quaternions (..., 4): child vectors into the parent frame."""
    qw, qv = quat_wxyz[..., :1], quat_wxyz[..., 1:]
    t = 2.0 * np.cross(qv, v)
    return v + qw * t + np.cross(qv, t)


def quat_wxyz_from_axis_angle(axis: np.ndarray, angle_rad: np.ndarray) -> np.ndarray:
    """Rotations by angle_rad (...) about unit axes (..., 3), broadcast: [cos(θ/2), axis·sin(θ/2)]."""
    half = 0.5 * np.asarray(angle_rad, dtype=float)
    axis = np.asarray(axis, dtype=float)
    shape = np.broadcast_shapes(axis.shape[:-1], half.shape)
    out = np.empty(shape + (4,))
    out[..., 0] = np.cos(half)
    sin = np.sin(half)
    for i in range(3):  # a component at a time: numpy is slow over a length-3 last axis
        out[..., i + 1] = axis[..., i] * sin
    return out


def matrices_from_quat_wxyz(quat_wxyz: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4)."""
    w, x, y, z = np.moveaxis(np.asarray(quat_wxyz, dtype=float), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=-1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=-1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=-2,
    )


def quat_wxyz_from_matrices(R: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) of rotation matrices (..., 3, 3), with w ≥ 0 (Shepperd's method)."""
    R = np.asarray(R, dtype=float)
    m00, m11, m22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    trace = m00 + m11 + m22
    # Four candidate formulas; pick per element the one with the largest (best-conditioned) diagonal.
    cand = np.stack(
        [
            np.stack([1 + trace, R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1),
            np.stack([R[..., 2, 1] - R[..., 1, 2], 1 + m00 - m11 - m22, R[..., 0, 1] + R[..., 1, 0], R[..., 0, 2] + R[..., 2, 0]], -1),
            np.stack([R[..., 0, 2] - R[..., 2, 0], R[..., 0, 1] + R[..., 1, 0], 1 - m00 + m11 - m22, R[..., 1, 2] + R[..., 2, 1]], -1),
            np.stack([R[..., 1, 0] - R[..., 0, 1], R[..., 0, 2] + R[..., 2, 0], R[..., 1, 2] + R[..., 2, 1], 1 - m00 - m11 + m22], -1),
        ],
        axis=-2,
    )  # fmt: skip
    pick = np.argmax(np.stack([trace, m00, m11, m22], axis=-1), axis=-1)
    q = np.take_along_axis(cand, pick[..., None, None], axis=-2)[..., 0, :]
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return positive_w(q)


def homogeneous(xyz: np.ndarray, quat_wxyz: np.ndarray) -> np.ndarray:
    """Homogeneous matrices (..., 4, 4) from translations (..., 3) [m] and unit quaternions (..., 4)."""
    xyz = np.asarray(xyz, dtype=float)
    T = np.zeros(xyz.shape[:-1] + (4, 4))
    T[..., :3, :3] = matrices_from_quat_wxyz(quat_wxyz)
    T[..., :3, 3] = xyz
    T[..., 3, 3] = 1.0
    return T
