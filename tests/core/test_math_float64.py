"""Batch math on float64 arrays: the type rule (float64 in, float64 out) and float64 precision."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sinewy.core import math as sm
from sinewy.core.math import _kernels

F32, F64 = np.float32, np.float64
rng = np.random.default_rng(64)
TIGHT = 1e-12


def unit_quats(n: int) -> np.ndarray:
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def same_rotation(a: np.ndarray, b: np.ndarray) -> float:
    """Largest componentwise gap between a and b up to sign (q and -q are one rotation)."""
    return float(np.max(np.minimum(np.abs(a - b).max(axis=-1), np.abs(a + b).max(axis=-1))))


def quat_matrix(q: np.ndarray) -> np.ndarray:
    """The textbook rotation matrix of unit quaternions (..., 4), float64, for reference."""
    x, y, z, w = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def exact_slerp(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    d = np.sum(a * b, axis=-1)
    b = b * np.where(d < 0, -1.0, 1.0)[:, None]
    # the angle from the chord (accurate at small angles, unlike arccos of the dot)
    theta = 2 * np.arctan2(np.linalg.norm(a - b, axis=-1), np.linalg.norm(a + b, axis=-1))
    w0 = np.sin((1 - t) * theta) / np.sin(theta)
    w1 = np.sin(t * theta) / np.sin(theta)
    return w0[:, None] * a + w1[:, None] * b


N = 2 * _kernels.CHUNK + 5  # across chunk boundaries
Q = unit_quats(N)
V = rng.normal(size=(N, 3))
T = rng.uniform(-3, 3, (N, 3))
S = rng.uniform(0.3, 3, (N, 3))


def every_function(a: np.ndarray, b: np.ndarray, v: np.ndarray, t: np.ndarray, s: np.ndarray):
    m = sm.trs_compose(t, a, s)
    return {
        "dot": sm.dot(v, t), "cross": sm.cross(v, t), "length": sm.length(v),
        "normalize": sm.normalize(v), "lerp": sm.lerp(v, t, 0.3),
        "quat_mul": sm.quat_mul(a, b), "quat_conj": sm.quat_conj(a),
        "quat_inverse": sm.quat_inverse(a), "quat_normalize": sm.quat_normalize(a),
        "quat_rotate": sm.quat_rotate(a, v), "quat_from_axis_angle":
            sm.quat_from_axis_angle(v, 0.4), "quat_to_axis_angle": sm.quat_to_axis_angle(a)[0],
        "quat_to_axis_angle.angle": sm.quat_to_axis_angle(a)[1],
        "quat_from_euler": sm.quat_from_euler(v, "ZXY"), "quat_to_euler": sm.quat_to_euler(a),
        "quat_to_mat3": sm.quat_to_mat3(a), "quat_to_mat4": sm.quat_to_mat4(a),
        "mat_to_quat": sm.mat_to_quat(m), "nlerp": sm.nlerp(a, b, 0.4),
        "slerp": sm.slerp(a, b, 0.4), "trs_compose": m,
        **{f"trs_decompose.{i}": x for i, x in enumerate(sm.trs_decompose(m))},
        "affine_inverse": sm.affine_inverse(m), "transform_points": sm.transform_points(m, v),
        "transform_vectors": sm.transform_vectors(m, v),
        "look_at": sm.look_at(t[:1], t[:1] + v[:1], (0.0, 1.0, 0.0)),
    }


def test_every_batch_function_keeps_float64_and_float32():
    b = unit_quats(N)
    for name, x in every_function(Q, b, V, T, S).items():
        assert x.dtype == F64, name
    f32 = (a.astype(F32) for a in (Q, b, V, T, S))
    for name, x in every_function(*f32).items():
        assert x.dtype == F32, name


def test_mixed_operands_and_parameters():
    q32 = Q[:4].astype(F32)
    assert sm.quat_mul(q32, Q[:4]).dtype == F64  # any float64 operand: float64
    assert sm.trs_compose(T[:4].astype(F32), q32, S[:4]).dtype == F64
    # per-element parameters (t, angles) follow the operands: a float64 t keeps float32
    assert sm.slerp(q32, q32, np.full(4, 0.5)).dtype == F32
    assert sm.lerp(V[:4].astype(F32), V[:4].astype(F32), np.full(4, 0.5)).dtype == F32
    assert sm.quat_from_axis_angle(V[:4].astype(F32), np.ones(4)).dtype == F32
    assert sm.quat_mul([0.0, 0, 0, 1], [0.0, 0, 0, 1]).dtype == F32  # lists: float32 as before
    assert sm.perspective(np.float64(1.0), 1.5, 0.1, 10.0).dtype == F32


def test_out_must_match_the_result_type():
    with pytest.raises(ValueError, match=r"out: expected a float64 array of shape \(4, 4, 4\)"):
        sm.quat_to_mat4(Q[:4], out=np.empty((4, 4, 4), F32))
    with pytest.raises(ValueError, match=r"out: expected a float32 array of shape \(4, 4\)"):
        sm.slerp(Q[:4].astype(F32), Q[:4].astype(F32), 0.5, out=np.empty((4, 4)))
    out = np.empty((N, 4, 4))
    assert sm.trs_compose(T, Q, S, out=out) is out
    np.testing.assert_array_equal(out, sm.trs_compose(T, Q, S))
    a, b = Q.copy(), unit_quats(N)
    expected = sm.slerp(a, b, 0.7)
    assert sm.slerp(a, b, 0.7, out=a) is a  # in place across chunks
    np.testing.assert_array_equal(a, expected)


def test_quaternion_algebra_to_float64_precision():
    b = unit_quats(N)
    identity = np.array([0, 0, 0, 1.0])
    assert np.abs(sm.quat_mul(Q, sm.quat_inverse(Q)) - identity).max() < TIGHT
    ab = sm.quat_to_mat3(sm.quat_mul(Q, b))
    assert np.abs(ab - quat_matrix(Q) @ quat_matrix(b)).max() < TIGHT  # b first, then a
    rotated = sm.quat_rotate(Q, V)
    assert np.abs(rotated - np.einsum("nij,nj->ni", quat_matrix(Q), V)).max() < TIGHT
    assert np.abs(np.linalg.norm(sm.quat_normalize(Q * 3.7), axis=1) - 1).max() < TIGHT
    axis, angle = sm.quat_to_axis_angle(Q)
    assert same_rotation(sm.quat_from_axis_angle(axis, angle), Q) < TIGHT


def test_matrix_round_trips_to_float64_precision():
    m = sm.quat_to_mat4(Q)
    assert np.abs(m[:, :3, :3] - quat_matrix(Q)).max() < TIGHT
    assert same_rotation(sm.mat_to_quat(m), Q) < TIGHT
    assert same_rotation(sm.mat_to_quat(m[:, :3, :3]), Q) < TIGHT
    composed = sm.trs_compose(T, Q, S)
    t, r, s = sm.trs_decompose(composed)
    assert np.abs(t - T).max() < TIGHT and np.abs(s - S).max() < TIGHT
    assert same_rotation(r, Q) < TIGHT
    assert np.abs(sm.trs_compose(t, r, s) - composed).max() < TIGHT
    product = composed @ sm.affine_inverse(composed)
    assert np.abs(product - np.eye(4)).max() < TIGHT
    points = sm.transform_points(composed, V)
    expected = np.einsum("nij,nj->ni", composed[:, :3, :3], V) + composed[:, :3, 3]
    assert np.abs(points - expected).max() < TIGHT


@pytest.mark.parametrize("order", sm.ORDERS)
def test_euler_round_trips_to_float64_precision(order):
    angles = rng.uniform(-3.1, 3.1, (500, 3))
    angles[:, "XYZ".index(order[1])] *= 0.45  # the middle angle within (-pi/2, pi/2)
    q = sm.quat_from_euler(angles, order)
    back = sm.quat_to_euler(q, order)
    assert same_rotation(sm.quat_from_euler(back, order), q) < TIGHT
    assert np.abs(np.angle(np.exp(1j * (back - angles)))).max() < 1e-11
    # at and next to gimbal lock the rotation still comes back (within 1e-9 rad of the lock it
    # is taken as locked: the last angle 0, an error of at most cos(middle))
    for offset in (0.0, 1e-10, 1e-8, 1e-6, 1e-4):
        angles[:, "XYZ".index(order[1])] = math.pi / 2 - offset
        q = sm.quat_from_euler(angles, order)
        gap = 1e-9 if offset < 1e-9 else TIGHT
        assert same_rotation(sm.quat_from_euler(sm.quat_to_euler(q, order), order), q) < gap


def test_slerp_matches_the_exact_formula_to_float64_precision():
    b = unit_quats(N)
    t = rng.uniform(0, 1, N)
    assert np.abs(sm.slerp(Q, b, t) - exact_slerp(Q, b, t)).max() < TIGHT
    # small angles, where float32 blends with lerp's weights, stay exact in float64
    for angle in (1e-2, 1e-4, 1e-6):
        near = sm.quat_mul(sm.quat_from_axis_angle(V[:64], angle), Q[:64])
        got = sm.slerp(Q[:64], near, t[:64])
        assert np.abs(got - exact_slerp(Q[:64], near, t[:64])).max() < TIGHT
        assert np.abs(np.linalg.norm(got, axis=1) - 1).max() < TIGHT
    assert np.isfinite(sm.slerp(Q, Q, 0.3)).all() and np.isfinite(sm.slerp(Q, -Q, 0.3)).all()
    nl = sm.nlerp(Q, b, 0.5)
    assert np.abs(nl - sm.slerp(Q, b, 0.5)).max() < TIGHT  # equal at the midpoint


def test_float64_is_more_precise_than_float32():
    """The point of the float64 path: a far vertex through a long chain keeps its precision."""
    chain = sm.trs_compose(T[:50] * 10, Q[:50], np.ones((50, 3)))
    world64, world32 = np.eye(4), np.eye(4, dtype=F32)
    for m in chain:
        world64 = world64 @ m
        world32 = world32 @ m.astype(F32)
    reference = np.eye(4)
    for m in sm.trs_compose(T[:50].astype(np.longdouble) * 10, Q[:50], np.ones((50, 3))):
        reference = reference @ m
    gap64 = np.abs(world64 - reference).max()
    gap32 = np.abs(world32 - reference).max()
    assert gap64 < 1e-9 < gap32
