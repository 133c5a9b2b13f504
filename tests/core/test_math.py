"""Batch math: properties (hypothesis) and concrete checks against PyGLM and hand-derived values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from campaign import cases, seed
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from pyglm import glm
from sinewy.core import math as sm
from sinewy.core.math import _kernels

# SINEWY_LONG=1 turns every property test into a long fuzz run
fuzz = settings(max_examples=cases(2000, 60), deadline=None)

F32 = np.float32
IDENTITY = np.array([0, 0, 0, 1], F32)
rng = np.random.default_rng(20261212)


def _unit_rows(a: np.ndarray) -> np.ndarray:
    a = a.astype(np.float64)
    norm = np.linalg.norm(a, axis=-1, keepdims=True)
    a = np.where(norm < 0.05, IDENTITY, a / np.where(norm < 0.05, 1, norm))
    return a.astype(F32)


def f32(x: float) -> float:
    """x rounded to float32 (hypothesis wants float32-exact bounds)."""
    return float(F32(x))


unit = st.floats(-1, 1, width=32)
quats = arrays(F32, st.tuples(st.integers(1, 5), st.just(4)), elements=unit).map(_unit_rows)
vec3s = arrays(F32, st.tuples(st.integers(1, 5), st.just(3)), elements=st.floats(-10, 10, width=32))
angles3 = arrays(F32, st.tuples(st.integers(1, 5), st.just(3)),
                 elements=st.floats(f32(-3.14), f32(3.14), width=32))


def random_quats(n: int) -> np.ndarray:
    return _unit_rows(rng.normal(size=(n, 4)))


def same_rotation(a: np.ndarray, b: np.ndarray, tol: float = 1e-5) -> bool:
    """Componentwise equal within ``tol`` up to sign (q and -q are the same rotation)."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    plus = np.max(np.abs(a - b), axis=-1)
    minus = np.max(np.abs(a + b), axis=-1)
    return bool(np.all(np.minimum(plus, minus) < tol))


def to_glm(q: np.ndarray) -> glm.quat:
    x, y, z, w = (float(c) for c in q)
    return glm.quat(w, x, y, z)


def from_glm(q: glm.quat) -> np.ndarray:
    return np.array([q.x, q.y, q.z, q.w], F32)


def rot(axis: int, angle: float) -> np.ndarray:
    """Elementary rotation matrix about X, Y or Z, derived by hand (right-handed)."""
    c, s = math.cos(angle), math.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m = np.eye(3)
    m[i, i] = m[j, j] = c
    m[i, j], m[j, i] = -s, s
    return m


# --- quaternion algebra --------------------------------------------------------------------------

@fuzz
@given(quats)
def test_q_times_conj_is_identity(q):
    np.testing.assert_allclose(sm.quat_mul(q, sm.quat_conj(q)), np.broadcast_to(IDENTITY, q.shape),
                               atol=2e-6)


@fuzz
@given(quats, quats)
def test_quat_mul_matches_glm(a, b):
    b = b[: len(a)] if len(b) >= len(a) else np.resize(b, a.shape)
    expected = [from_glm(to_glm(x) * to_glm(y)) for x, y in zip(a, b, strict=True)]
    np.testing.assert_allclose(sm.quat_mul(a, b), expected, atol=1e-6)


def test_quat_mul_applies_right_operand_first():
    ax = sm.quat_from_axis_angle([1, 0, 0], math.pi / 2)
    ay = sm.quat_from_axis_angle([0, 1, 0], math.pi / 2)
    v = np.array([0, 0, 1], F32)
    # x first: (0,0,1) -> (0,-1,0); then y: unchanged
    np.testing.assert_allclose(sm.quat_rotate(sm.quat_mul(ay, ax), v), [0, -1, 0], atol=1e-6)


@fuzz
@given(arrays(F32, st.tuples(st.integers(1, 5), st.just(4)), elements=unit))
def test_inverse_round_trips(q):
    q = np.where(np.linalg.norm(q, axis=-1, keepdims=True) < 0.1, IDENTITY, q)  # not unit
    inv = sm.quat_inverse(q)
    np.testing.assert_allclose(sm.quat_mul(q, inv), np.broadcast_to(IDENTITY, q.shape), atol=1e-5)
    np.testing.assert_allclose(sm.quat_inverse(inv), q, rtol=1e-5, atol=1e-6)


def test_inverse_of_zero_names_the_index():
    q = np.array([[0, 0, 0, 1], [0, 0, 0, 0]], F32)
    with pytest.raises(ValueError, match=r"zero quaternion at index \(1,\)"):
        sm.quat_inverse(q)


def test_normalize_gives_unit_and_zero_becomes_identity():
    q = np.array([[0, 0, 0, 2], [1, 1, 1, 1], [0, 0, 0, 0], [3, 0, 4, 0]], F32)
    np.testing.assert_allclose(sm.quat_normalize(q),
                               [[0, 0, 0, 1], [.5, .5, .5, .5], [0, 0, 0, 1], [.6, 0, .8, 0]],
                               atol=1e-7)


@fuzz
@given(quats, vec3s)
def test_rotate_matches_glm(q, v):
    v = np.resize(v, (len(q), 3))
    expected = [np.array(to_glm(a) * glm.vec3(*map(float, b))) for a, b in zip(q, v, strict=True)]
    np.testing.assert_allclose(sm.quat_rotate(q, v), expected, atol=1e-4)


def test_axis_angle_matches_glm_and_round_trips():
    axis = rng.normal(size=(50, 3)).astype(F32)
    angle = rng.uniform(-6, 6, 50).astype(F32)
    q = sm.quat_from_axis_angle(axis, angle)
    expected = [from_glm(glm.angleAxis(float(a), glm.normalize(glm.vec3(*map(float, x)))))
                for x, a in zip(axis, angle, strict=True)]
    np.testing.assert_allclose(q, expected, atol=1e-6)
    back_axis, back_angle = sm.quat_to_axis_angle(q)
    assert np.all((back_angle >= 0) & (back_angle <= math.pi + 1e-6))
    assert same_rotation(sm.quat_from_axis_angle(back_axis, back_angle), q)


def test_axis_angle_of_identity_is_x_axis_zero_angle():
    axis, angle = sm.quat_to_axis_angle(IDENTITY)
    np.testing.assert_array_equal(axis, [1, 0, 0])
    assert angle == 0


# --- Euler angles --------------------------------------------------------------------------------

@pytest.mark.parametrize("order", sm.ORDERS)
def test_euler_matches_hand_derived_matrices(order):
    angles = np.array([0.3, -0.7, 1.1])
    expected = np.eye(3)
    for axis in order:  # the first letter is applied first: R = R3 @ R2 @ R1
        index = "XYZ".index(axis)
        expected = rot(index, angles[index]) @ expected
    q = sm.quat_from_euler(angles.astype(F32), order)
    np.testing.assert_allclose(sm.quat_to_mat3(q), expected, atol=1e-6)


def test_euler_xyz_matches_glm():
    angles = glm.vec3(0.4, -0.2, 0.9)
    q = sm.quat_from_euler(np.array(angles), "XYZ")
    assert same_rotation(q, from_glm(glm.quat(angles)), tol=1e-6)
    expected = np.array(glm.eulerAngles(glm.quat(angles)))
    np.testing.assert_allclose(sm.quat_to_euler(q, "XYZ"), expected, atol=1e-5)


@pytest.mark.parametrize("order", sm.ORDERS)
@fuzz
@given(angles=angles3)
def test_euler_round_trips(order, angles):
    q = sm.quat_from_euler(angles, order)
    back = sm.quat_to_euler(q, order)
    assert same_rotation(sm.quat_from_euler(back, order), q)
    middle = "XYZ".index(order[1])
    assert np.all(np.abs(back[..., middle]) <= math.pi / 2 + 1e-6)
    inner = np.abs(angles[..., middle]) < math.pi / 2 - 0.05
    if np.any(inner):  # away from gimbal lock, principal-range angles come back as they were
        wrapped = np.angle(np.exp(1j * (back[inner] - angles[inner])))
        np.testing.assert_allclose(wrapped, 0, atol=2e-4)


@pytest.mark.parametrize("order", sm.ORDERS)
@pytest.mark.parametrize("offset", [0.0, 1e-7, 1e-6, 1e-5, 1e-3])
@pytest.mark.parametrize("sign", [1, -1])
def test_euler_at_and_near_gimbal_lock_reproduces_rotation(order, offset, sign):
    angles = np.zeros(3, F32)
    angles["XYZ".index(order[0])] = 0.4
    angles["XYZ".index(order[1])] = sign * (math.pi / 2 - offset)
    angles["XYZ".index(order[2])] = -0.3
    q = sm.quat_from_euler(angles, order)
    back = sm.quat_to_euler(q, order)
    if offset == 0:
        assert back["XYZ".index(order[2])] == 0
    assert same_rotation(sm.quat_from_euler(back, order), q, tol=2e-6)


def test_bad_order_is_named():
    with pytest.raises(ValueError, match="order: expected one of XYZ"):
        sm.quat_from_euler(np.zeros(3), "XYX")


# --- quaternion <-> matrix -----------------------------------------------------------------------

@fuzz
@given(quats)
def test_quat_to_mat_matches_glm(q):
    expected = np.array([np.array(glm.mat4_cast(to_glm(a))) for a in q])
    np.testing.assert_allclose(sm.quat_to_mat4(q), expected, atol=1e-6)
    np.testing.assert_allclose(sm.quat_to_mat3(q), expected[:, :3, :3], atol=1e-6)


@fuzz
@given(quats)
def test_matrix_quat_round_trip(q):
    back = sm.mat_to_quat(sm.quat_to_mat4(q))
    assert same_rotation(back, q)
    np.testing.assert_allclose(np.linalg.norm(back, axis=-1), 1, atol=1e-6)
    np.testing.assert_allclose(sm.quat_to_mat3(back), sm.quat_to_mat3(q), atol=2e-6)


def test_mat_to_quat_half_turns_about_each_axis():
    for axis in range(3):
        q = sm.mat_to_quat(rot(axis, math.pi))
        expected = np.zeros(4, F32)
        expected[axis] = 1
        assert same_rotation(q, expected, tol=1e-6)


def test_mat_to_quat_matches_glm_quat_cast():
    q = random_quats(20)
    m = sm.quat_to_mat3(q)
    expected = [from_glm(glm.quat_cast(glm.mat3(*a.T.ravel().tolist()))) for a in m]
    assert same_rotation(sm.mat_to_quat(m), np.array(expected))


# --- TRS and affine inverse ----------------------------------------------------------------------

trs_scales = arrays(F32, st.tuples(st.integers(1, 5), st.just(3)),
                    elements=st.floats(f32(0.1), 5, width=32))


@fuzz
@given(vec3s, quats, trs_scales)
def test_trs_compose_matches_glm_and_decomposes(t, r, s):
    n = min(len(t), len(r), len(s))
    t, r, s = t[:n], r[:n], s[:n]
    m = sm.trs_compose(t, r, s)
    for i in range(n):
        g = glm.translate(glm.mat4(1), glm.vec3(*map(float, t[i])))
        g = g * glm.mat4_cast(to_glm(r[i])) * glm.scale(glm.mat4(1), glm.vec3(*map(float, s[i])))
        np.testing.assert_allclose(m[i], np.array(g), atol=1e-5)
    t2, r2, s2 = sm.trs_decompose(m)
    np.testing.assert_allclose(t2, t, atol=1e-6)
    np.testing.assert_allclose(s2, s, rtol=1e-5)
    assert same_rotation(r2, r, tol=1e-4)


def test_trs_decompose_mirror_gets_negative_x_scale():
    m = sm.trs_compose([1, 2, 3], sm.quat_from_axis_angle([0, 1, 0], 0.5), [2, -3, 4])
    t, r, s = sm.trs_decompose(m)
    np.testing.assert_allclose(s, [-2, 3, 4], rtol=1e-6)
    np.testing.assert_allclose(sm.trs_compose(t, r, s), m, atol=1e-6)


@fuzz
@given(vec3s, quats, trs_scales)
def test_affine_inverse_round_trips(t, r, s):
    n = min(len(t), len(r), len(s))
    m = sm.trs_compose(t[:n], r[:n], s[:n])
    m[:, 0, 1] += 0.3  # shear too
    inv = sm.affine_inverse(m)
    np.testing.assert_allclose(m @ inv, np.broadcast_to(np.eye(4), m.shape), atol=1e-4)
    np.testing.assert_allclose(inv, np.linalg.inv(m.astype(np.float64)), rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(sm.affine_inverse(inv), m, rtol=1e-4, atol=1e-4)


def test_affine_inverse_rejects_projection_and_singular():
    m = np.stack([np.eye(4, dtype=F32), sm.perspective(1.0, 1.0, 0.1, 10.0)])
    with pytest.raises(ValueError, match=r"matrix \(1,\) is not affine"):
        sm.affine_inverse(m)
    singular = np.eye(4, dtype=F32)
    singular[2, 2] = 0
    with pytest.raises(ValueError, match="singular"):
        sm.affine_inverse(singular)


# --- interpolation -------------------------------------------------------------------------------

@fuzz
@given(quats, quats)
def test_slerp_endpoints_and_unit_length(a, b):
    b = np.resize(b, a.shape)
    flip = np.where(np.sum(a * b, axis=-1, keepdims=True) < 0, -1, 1).astype(F32)
    np.testing.assert_allclose(sm.slerp(a, b, 0.0), a, atol=2e-6)
    np.testing.assert_allclose(sm.slerp(a, b, 1.0), b * flip, atol=2e-6)
    for t in (0.25, 0.5, 0.9):
        np.testing.assert_allclose(np.linalg.norm(sm.slerp(a, b, t), axis=-1), 1, atol=2e-6)


@fuzz
@given(quats, quats, st.floats(0, 1))
def test_slerp_matches_glm_and_has_constant_speed(a, b, t):
    b = np.resize(b, a.shape)
    out = sm.slerp(a, b, t)
    expected = [from_glm(glm.slerp(to_glm(x), to_glm(y), t)) for x, y in zip(a, b, strict=True)]
    assert same_rotation(out, np.array(expected), tol=2e-5)
    angle = 2 * np.arccos(np.clip(np.abs(np.sum(a.astype(np.float64) * b, axis=-1)), 0, 1))
    travelled = 2 * np.arccos(np.clip(np.abs(np.sum(a.astype(np.float64) * out, axis=-1)), 0, 1))
    np.testing.assert_allclose(travelled, t * angle, atol=2e-3)


def test_slerp_takes_the_shorter_arc():
    a = sm.quat_from_axis_angle([0, 0, 1], 0.2)
    b = -sm.quat_from_axis_angle([0, 0, 1], 0.6)  # the same rotation, far hemisphere
    np.testing.assert_allclose(sm.slerp(a, b, 0.5), sm.quat_from_axis_angle([0, 0, 1], 0.4),
                               atol=1e-6)


def test_slerp_near_parallel_has_no_nan():
    a = random_quats(8)
    nudged = sm.quat_normalize(a + np.float32(1e-6))
    for b in (a, -a, nudged):
        out = sm.slerp(a, b, 0.3)
        assert np.all(np.isfinite(out))
        np.testing.assert_allclose(np.abs(np.sum(out * a, axis=-1)), 1, atol=1e-6)


def test_slerp_per_element_t_and_leading_shape():
    a = random_quats(24).reshape(2, 3, 4, 4)
    b = random_quats(24).reshape(2, 3, 4, 4)
    t = rng.uniform(0, 1, (2, 3, 4)).astype(F32)
    out = sm.slerp(a, b, t)
    assert out.shape == (2, 3, 4, 4)
    flat = sm.slerp(a.reshape(-1, 4)[5], b.reshape(-1, 4)[5], t.reshape(-1)[5])
    np.testing.assert_allclose(out.reshape(-1, 4)[5], flat, atol=1e-7)


@fuzz
@given(quats, quats, st.floats(0, 1))
def test_nlerp_is_unit_and_near_slerp(a, b, t):
    b = np.resize(b, a.shape)
    out = sm.nlerp(a, b, t)
    np.testing.assert_allclose(np.linalg.norm(out, axis=-1), 1, atol=2e-6)
    np.testing.assert_allclose(sm.nlerp(a, b, 0.0), a, atol=2e-6)
    close = np.abs(np.sum(a * b, axis=-1)) > 0.999
    if np.any(close):
        np.testing.assert_allclose(out[close], sm.slerp(a, b, t)[close], atol=1e-4)


# --- batches, broadcasting, out= and chunk boundaries --------------------------------------------

def test_chunk_boundaries_and_out():
    n = 2 * _kernels.CHUNK + 3
    a, b = random_quats(n), random_quats(n)
    out = np.empty((n, 4), F32)
    assert sm.slerp(a, b, 0.4, out=out) is out
    np.testing.assert_allclose(out[-3:], sm.slerp(a[-3:], b[-3:], 0.4), atol=1e-7)
    mats = np.empty((n, 4, 4), F32)
    sm.quat_to_mat4(a, out=mats)
    np.testing.assert_allclose(mats[_kernels.CHUNK], sm.quat_to_mat4(a[_kernels.CHUNK]), atol=1e-7)
    np.testing.assert_allclose(sm.quat_mul(a, b)[-1], sm.quat_mul(a[-1], b[-1]), atol=1e-7)
    t = rng.uniform(0, 1, n).astype(F32)
    np.testing.assert_allclose(sm.lerp(a, b, t), a + t[:, None] * (b - a), atol=1e-6)
    np.testing.assert_allclose(sm.lerp(a[0], b, 0.5), a[0] + 0.5 * (b - a[0]), atol=1e-6)


def test_matrix_kernels_across_chunks_and_error_index():
    n = 2 * _kernels.CHUNK + 3
    t = rng.normal(size=(n, 3)).astype(F32)
    s = rng.uniform(0.2, 3, (n, 3)).astype(F32)
    m = sm.trs_compose(t, random_quats(n), s)
    t2, r2, s2 = sm.trs_decompose(m)
    np.testing.assert_allclose(sm.trs_compose(t2, r2, s2), m, atol=2e-5)
    inv = sm.affine_inverse(m)
    np.testing.assert_allclose((m @ inv)[-5:], np.broadcast_to(np.eye(4), (5, 4, 4)), atol=1e-5)
    batch = m.reshape(1, n, 4, 4).copy()
    batch[0, n - 2, :3, 2] = 0
    with pytest.raises(ValueError, match=rf"matrix \(0, {n - 2}\) has a singular"):
        sm.affine_inverse(batch)


def test_in_place_update():
    n = _kernels.CHUNK + 7
    a, b = random_quats(n), random_quats(n)
    for fn, args in ((sm.quat_mul, ()), (sm.slerp, (0.3,)), (sm.nlerp, (0.6,))):
        expected = fn(a, b, *args)
        for target in (a, b):
            x, y = a.copy(), b.copy()
            fn(x, y, *args, out=x if target is a else y)
            np.testing.assert_allclose(x if target is a else y, expected, atol=1e-7)
    m = sm.trs_compose(rng.normal(size=(n, 3)), a, rng.uniform(0.5, 2, (n, 3)))
    expected = sm.affine_inverse(m)
    sm.affine_inverse(m, out=m)
    np.testing.assert_allclose(m, expected, atol=1e-6)


def test_single_value_broadcasts_against_a_batch():
    q = random_quats(6).reshape(2, 3, 4)
    r = random_quats(1)[0]
    np.testing.assert_allclose(sm.quat_mul(r, q)[1, 2], sm.quat_mul(r, q[1, 2]), atol=1e-7)
    np.testing.assert_allclose(sm.slerp(IDENTITY, q, 0.5)[0, 1], sm.slerp(IDENTITY, q[0, 1], 0.5),
                               atol=1e-7)
    t = sm.trs_compose(np.zeros(3), q, np.ones(3))
    np.testing.assert_allclose(t, sm.quat_to_mat4(q), atol=1e-7)


def test_non_float64_input_gives_float32_and_empty_batches_work():
    assert sm.quat_mul([0, 0, 0, 1], np.eye(4, dtype=np.int64)[3]).dtype == F32
    assert sm.quat_mul(np.eye(4, dtype=np.float16)[3], IDENTITY).dtype == F32
    assert sm.slerp(np.zeros((0, 4)), np.zeros((0, 4)), 0.5).shape == (0, 4)
    assert sm.quat_to_mat4(np.zeros((0, 4))).shape == (0, 4, 4)


def test_bad_shapes_and_out_are_named():
    with pytest.raises(ValueError, match=r"quat_mul: a: expected shape \(\.\.\., 4\)"):
        sm.quat_mul(np.zeros(3), IDENTITY)
    with pytest.raises(ValueError, match="do not broadcast"):
        sm.quat_mul(np.zeros((2, 4)), np.zeros((3, 4)))
    with pytest.raises(ValueError, match=r"out: expected a float32 array of shape \(2, 4, 4\)"):
        sm.quat_to_mat4(np.zeros((2, 4), F32), out=np.empty((2, 4, 4)))
    with pytest.raises(ValueError, match=r"mat_to_quat: m: expected shape"):
        sm.mat_to_quat(np.zeros((2, 5)))


# --- vectors -------------------------------------------------------------------------------------

@fuzz
@given(vec3s, vec3s)
def test_vector_ops_match_numpy(a, b):
    b = np.resize(b, a.shape)
    np.testing.assert_allclose(sm.dot(a, b), np.sum(a.astype(np.float64) * b, axis=-1),
                               rtol=1e-5, atol=1e-3)
    np.testing.assert_allclose(sm.cross(a, b), np.cross(a, b), rtol=1e-5, atol=1e-3)
    np.testing.assert_allclose(sm.length(a), np.linalg.norm(a, axis=-1), rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(sm.lerp(a, b, 0.25), a + 0.25 * (b - a), rtol=1e-5, atol=1e-5)
    unit_a = sm.normalize(a)
    nonzero = np.linalg.norm(a, axis=-1) > 1e-6
    np.testing.assert_allclose(np.linalg.norm(unit_a[nonzero], axis=-1), 1, atol=1e-6)


def test_normalize_keeps_zero_vectors_zero():
    np.testing.assert_array_equal(sm.normalize(np.zeros((2, 3))), np.zeros((2, 3)))


def test_transform_points_and_vectors():
    m = sm.trs_compose([1, 2, 3], sm.quat_from_axis_angle([0, 0, 1], math.pi / 2), [2, 2, 2])
    np.testing.assert_allclose(sm.transform_points(m, [1, 0, 0]), [1, 4, 3], atol=1e-6)
    np.testing.assert_allclose(sm.transform_vectors(m, [[1, 0, 0], [0, 0, 1]]),
                               [[0, 2, 0], [0, 0, 2]], atol=1e-6)


# --- camera matrices -----------------------------------------------------------------------------

def test_look_at_matches_glm():
    eye, target, up = glm.vec3(1, 2, 5), glm.vec3(0, 0.5, -1), glm.vec3(0, 1, 0)
    np.testing.assert_allclose(sm.look_at(np.array(eye), np.array(target), np.array(up)),
                               np.array(glm.lookAtRH(eye, target, up)), atol=1e-6)
    view = sm.look_at([0, 0, 5], [0, 0, 0])
    np.testing.assert_allclose(sm.transform_points(view, [0, 0, 0]), [0, 0, -5], atol=1e-6)


def test_look_at_degenerate_is_an_error():
    with pytest.raises(ValueError, match="eye equals target"):
        sm.look_at([1, 1, 1], [1, 1, 1])
    with pytest.raises(ValueError, match="up is parallel"):
        sm.look_at([0, 0, 0], [0, 3, 0], [0, 1, 0])


def test_projections_match_glm_and_clip_range():
    p = sm.perspective(1.1, 16 / 9, 0.1, 50.0)
    np.testing.assert_allclose(p, np.array(glm.perspectiveRH_NO(1.1, 16 / 9, 0.1, 50.0)), rtol=1e-6)
    for depth, ndc in ((-0.1, -1.0), (-50.0, 1.0)):
        clip = p @ np.array([0, 0, depth, 1], F32)
        assert clip[2] / clip[3] == pytest.approx(ndc, abs=1e-5)
    inf = sm.perspective(1.1, 1.0, 0.1, np.inf)
    clip = inf @ np.array([0, 0, -1e7, 1], F32)
    assert clip[2] / clip[3] == pytest.approx(1.0, abs=1e-5)
    o = sm.orthographic(-2, 3, -1, 4, 0.5, 20)
    np.testing.assert_allclose(o, np.array(glm.orthoRH_NO(-2, 3, -1, 4, 0.5, 20)), rtol=1e-6)
    assert sm.perspective(np.array([0.5, 1.0]), 1.0, 0.1, 10.0).shape == (2, 4, 4)


@pytest.mark.parametrize(("args", "field"), [
    ((0.0, 1.0, 0.1, 10.0), "fovy"), ((1.0, -1.0, 0.1, 10.0), "aspect"),
    ((1.0, 1.0, 0.0, 10.0), "near"), ((1.0, 1.0, 1.0, 0.5), "far"),
])
def test_perspective_names_the_bad_field(args, field):
    with pytest.raises(ValueError, match=f"perspective: {field}"):
        sm.perspective(*args)


# --- long runs -----------------------------------------------------------------------------------

@pytest.mark.slow
def test_long_million_round_trips_against_float64():
    n = cases(1_000_000, 100_000)
    rng = np.random.default_rng(seed(7))
    a, b = (_unit_rows(rng.normal(size=(n, 4)).astype(F32)) for _ in range(2))
    assert same_rotation(sm.mat_to_quat(sm.quat_to_mat4(a)), a, tol=1e-5)
    t = rng.uniform(0, 1, n).astype(F32)
    a64, b64 = a.astype(np.float64), b.astype(np.float64)
    d = np.sum(a64 * b64, axis=-1)
    b64 *= np.where(d < 0, -1, 1)[:, None]
    theta = np.arccos(np.clip(np.abs(d), 0, 1))
    safe = np.where(theta < 1e-9, 1, np.sin(theta))
    w0 = np.where(theta < 1e-9, 1 - t, np.sin((1 - t) * theta) / safe)
    w1 = np.where(theta < 1e-9, t, np.sin(t * theta) / safe)
    expected = w0[:, None] * a64 + w1[:, None] * b64
    assert np.abs(sm.slerp(a, b, t) - expected).max() < 2e-6


def test_a_zero_axis_gives_the_identity_not_a_non_unit_quaternion():
    # angular velocity integration: quat_from_axis_angle(omega, |omega| * dt) with omega == 0
    axes = np.array([[0, 0, 0], [0, 2, 0], [1e-20, 0, 0]], np.float32)
    q = sm.quat_from_axis_angle(axes, np.float32(0.7))
    np.testing.assert_allclose(q[0], [0, 0, 0, 1])
    np.testing.assert_allclose(q[1], [0, math.sin(0.35), 0, math.cos(0.35)], atol=1e-6)
    np.testing.assert_allclose(q[2], [0, 0, 0, 1])
    q64 = sm.quat_from_axis_angle(np.zeros((2, 1, 3)), np.array([0.5, 1.0]))
    assert q64.shape == (2, 2, 4) and q64.dtype == np.float64
    np.testing.assert_array_equal(q64, np.broadcast_to([0, 0, 0, 1], (2, 2, 4)))


def test_look_at_errors_name_the_index_plainly():
    eyes = np.zeros((3, 3), np.float32)
    targets = np.array([[0, 0, -1], [0, 0, -1], [0, 0, 0]], np.float32)
    with pytest.raises(ValueError, match=r"eye equals target at index \(2,\)$"):
        sm.look_at(eyes, targets)


def test_world_matrices_by_level_match_a_per_node_walk() -> None:
    """A tree of depth 3 (two roots), with two leading frame axes, float32 and float64."""
    from sinewy.core.math import world_matrices

    parents = np.array([-1, -1, 0, 0, 1, 2, 4], np.intp)
    levels = np.array([[0, 2], [2, 5], [5, 7]], np.intp)
    rng = np.random.default_rng(3)
    for dtype in (np.float32, np.float64):
        local = np.zeros((2, 3, 7, 4, 4), dtype)
        local[..., :3, :] = rng.normal(size=(2, 3, 7, 3, 4))
        local[..., 3, 3] = 1
        expected = local.astype(np.float64)
        for i, p in enumerate(parents):
            if p >= 0:
                expected[..., i, :, :] = expected[..., p, :, :] @ expected[..., i, :, :]
        out = np.empty_like(local)
        got = world_matrices(local, parents, levels, out=out)
        assert got is out and got.dtype == dtype
        np.testing.assert_allclose(got, expected, rtol=1e-4 if dtype == np.float32 else 1e-12)
        assert world_matrices(local[0, 0], parents, [(0, 2), (2, 5), (5, 7)]).shape == (7, 4, 4)


def test_a_world_pass_follows_its_arrays_over_frames() -> None:
    """``WorldPass`` made once over fixed arrays, run each frame as the local matrices change
    in place (as ``PoseBatch`` does), against a per-node walk."""
    from sinewy.core.math import WorldPass

    parents = np.array([-1, 0, 1, 1, 3, 4], np.intp)
    levels = [(0, 1), (1, 2), (2, 4), (4, 5), (5, 6)]
    rng = np.random.default_rng(8)
    local = np.zeros((4, 6, 4, 4), np.float32)
    world = np.empty_like(local)
    world_pass = WorldPass(local, parents, levels, world)
    for _ in range(6):
        local[..., :3, :] = rng.normal(size=(4, 6, 3, 4))
        local[..., 3, 3] = 1
        expected = local.astype(np.float64)
        for i, p in enumerate(parents):
            if p >= 0:
                expected[:, i] = expected[:, p] @ expected[:, i]
        assert world_pass.run() is world
        np.testing.assert_allclose(world, expected, rtol=1e-4, atol=1e-5)


def test_world_matrices_name_bad_shapes() -> None:
    from sinewy.core.math import world_matrices

    with pytest.raises(ValueError, match=r"local: expected shape \(\.\.\., N, 4, 4\)"):
        world_matrices(np.zeros((3, 3, 3)), np.array([-1, 0, 1]), [(0, 1), (1, 2), (2, 3)])
    with pytest.raises(ValueError, match="out: expected shape"):
        world_matrices(np.zeros((2, 4, 4)), np.array([-1, 0]), [(0, 1), (1, 2)],
                       out=np.zeros((3, 4, 4)))
