"""urvel.rotations: conversions round-trip, the numpy and Pinocchio forms agree, and the two quaternion
orders are only ever swapped, never mixed."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from urvel.rotations import (
    homogeneous,
    log3,
    matrices_from_quat_wxyz,
    matrix_about,
    matrix_from_axis_angle,
    matrix_from_quat_wxyz,
    matrix_from_rpy,
    positive_w,
    quat_multiply,
    quat_rotate,
    quat_wxyz_from_axis_angle,
    quat_wxyz_from_matrices,
    quat_wxyz_from_matrix,
    rpy_from_matrix,
    wxyz_from_xyzw,
    xyzw_from_wxyz,
)

rng = np.random.default_rng(4)


def _axes(n: int) -> np.ndarray:
    axes = rng.normal(size=(n, 3))
    return axes / np.linalg.norm(axes, axis=1, keepdims=True)


def _rotations(n: int = 400) -> np.ndarray:
    """Random rotations, a quarter of them within 1e-6 rad of a half turn (where w ≈ 0)."""
    angles = np.concatenate([rng.uniform(0, math.pi, n - n // 4), math.pi - rng.uniform(0, 1e-6, n // 4)])
    return np.array([pin.exp3(a * t) for a, t in zip(_axes(n), angles, strict=True)])


def test_rpy_matrix_round_trip():
    """rpy → matrix → rpy gives the angles back (pitch inside ±π/2), and the matrix is Rz(y)·Ry(p)·Rx(r)."""
    for r, p, y in rng.uniform([-3, -1.5, -3], [3, 1.5, 3], (200, 3)):
        R = matrix_from_rpy(r, p, y)
        np.testing.assert_allclose(rpy_from_matrix(R), [r, p, y], atol=1e-12)
        np.testing.assert_allclose(
            R, matrix_about("z", y) @ matrix_about("y", p) @ matrix_about("x", r), atol=1e-15
        )


def test_matrix_quaternion_round_trips():
    """matrix → quaternion → matrix is the identity for both the Pinocchio and the numpy forms, half turns included."""
    Rs = _rotations()
    for R in Rs[::8]:
        np.testing.assert_allclose(matrix_from_quat_wxyz(quat_wxyz_from_matrix(R)), R, atol=1e-12)
    np.testing.assert_allclose(matrices_from_quat_wxyz(quat_wxyz_from_matrices(Rs)), Rs, atol=1e-12)


def test_numpy_quaternions_are_pinocchios_with_w_positive():
    """The batched quaternion of a matrix is Pinocchio's, up to the sign that makes w ≥ 0."""
    Rs = _rotations()
    ours = quat_wxyz_from_matrices(Rs)
    ref = np.array([quat_wxyz_from_matrix(R) for R in Rs])
    assert np.all(ours[:, 0] >= 0)
    np.testing.assert_allclose(np.abs(np.sum(ours * ref, axis=1)), 1.0, atol=1e-12)  # ±, near π both w ≈ 0
    far = np.abs(ref[:, 0]) > 1e-3
    np.testing.assert_allclose(ours[far], positive_w(ref[far]), atol=1e-12)


def test_orders_swap_and_match_pinocchio():
    """wxyz_from_xyzw reads Pinocchio's coeffs() and XYZQUAT order; xyzw_from_wxyz undoes it exactly."""
    Rs = _rotations(50)
    for R in Rs:
        xyzquat = pin.SE3ToXYZQUAT(pin.SE3(R, np.zeros(3)))
        np.testing.assert_array_equal(
            wxyz_from_xyzw(pin.Quaternion(R).normalized().coeffs()), quat_wxyz_from_matrix(R)
        )
        np.testing.assert_allclose(matrices_from_quat_wxyz(wxyz_from_xyzw(xyzquat[3:])), R, atol=1e-12)
    q = rng.normal(size=(7, 5, 4))
    np.testing.assert_array_equal(xyzw_from_wxyz(wxyz_from_xyzw(q)), q)
    np.testing.assert_array_equal(xyzw_from_wxyz(q)[..., 3], q[..., 0])


def test_product_and_rotation_are_the_matrix_ones():
    """a ⊗ b is the rotation R_a·R_b, and quat_rotate(q, v) is R_q·v."""
    a, b = quat_wxyz_from_matrices(_rotations(100)), quat_wxyz_from_matrices(_rotations(100))
    Ra, Rb = matrices_from_quat_wxyz(a), matrices_from_quat_wxyz(b)
    np.testing.assert_allclose(matrices_from_quat_wxyz(quat_multiply(a, b)), Ra @ Rb, atol=1e-12)
    v = rng.normal(size=(100, 3))
    np.testing.assert_allclose(quat_rotate(a, v), np.einsum("nij,nj->ni", Ra, v), atol=1e-12)


def _signed_zeros(shape: tuple[int, ...]) -> np.ndarray:
    """Normal numbers, a fifth of them +0.0 and a fifth −0.0 (where a changed order of operations shows)."""
    x = rng.normal(size=shape) * 10.0 ** rng.integers(-6, 6, shape)
    x[rng.random(shape) < 0.2] = 0.0
    x[rng.random(shape) < 0.2] = -0.0
    return x


@pytest.mark.parametrize(
    "shapes", [((4,), (4,)), ((300, 4), (300, 4)), ((6, 1, 4), (6, 200, 4)), ((4,), (9, 4))]
)
def test_product_has_the_bits_of_the_textbook_form(shapes):
    """quat_multiply gives, to the bit (signed zeros included), w = a_w b_w − Σ a_v b_v and
    v = a_w b_v + b_w a_v + a_v × b_v as np.sum and np.cross compute them: /tf's bytes do not change."""
    a, b = _signed_zeros(shapes[0]), _signed_zeros(shapes[1])
    aw, av, bw, bv = a[..., :1], a[..., 1:], b[..., :1], b[..., 1:]
    w = aw * bw - np.sum(av * bv, axis=-1, keepdims=True)
    textbook = np.concatenate([w, aw * bv + bw * av + np.cross(av, bv)], axis=-1)
    assert quat_multiply(a, b).tobytes() == textbook.tobytes()


def test_axis_angle_quaternion_has_the_bits_of_the_textbook_form():
    """quat_wxyz_from_axis_angle is [cos(θ/2), axis·sin(θ/2)] to the bit, broadcast over leading axes."""
    axis, angle = _signed_zeros((6, 1, 3)), _signed_zeros((6, 300))
    half = 0.5 * angle
    textbook = np.concatenate([np.cos(half)[..., None], axis * np.sin(half)[..., None]], axis=-1)
    assert quat_wxyz_from_axis_angle(axis, angle).tobytes() == textbook.tobytes()


@pytest.mark.parametrize("axis", ["x", "y", "z"])
def test_axis_angle_forms_agree(axis):
    """An elementary rotation, the axis-angle matrix and the axis-angle quaternion are one rotation; log3 inverts them."""
    unit = np.eye(3)["xyz".index(axis)]
    for angle in rng.uniform(-3.1, 3.1, 20):
        R = matrix_from_axis_angle(2.5 * unit, angle)  # any length of axis
        np.testing.assert_allclose(R, matrix_about(axis, angle), atol=1e-15)
        np.testing.assert_allclose(
            matrices_from_quat_wxyz(quat_wxyz_from_axis_angle(unit, angle)), R, atol=1e-15
        )
        np.testing.assert_allclose(log3(R), unit * angle, atol=1e-12)


def test_homogeneous_is_rotation_then_translation():
    """homogeneous(t, q) maps a point p to R_q·p + t, over leading axes."""
    q, t, p = quat_wxyz_from_matrices(_rotations(20)), rng.normal(size=(20, 3)), rng.normal(size=(20, 3))
    T = homogeneous(t, q)
    mapped = np.einsum("nij,nj->ni", T, np.concatenate([p, np.ones((20, 1))], axis=1))
    np.testing.assert_allclose(mapped[:, :3], quat_rotate(q, p) + t, atol=1e-12)
    np.testing.assert_array_equal(T[:, 3], np.tile([0.0, 0.0, 0.0, 1.0], (20, 1)))
