"""Value types Vec3, Quat, Mat4: engine conventions and agreement with the batch functions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pyglm import glm
from sinewy.core import math as sm
from sinewy.core.math import Mat4, Quat, Vec3

F32 = np.float32
rng = np.random.default_rng(7)


def random_quat() -> Quat:
    return Quat.from_numpy(sm.quat_normalize(rng.normal(size=4)))


def test_quat_is_xyzw_at_the_surface():
    q = Quat(0.1, 0.2, 0.3, 0.9)
    assert (q.x, q.y, q.z, q.w) == pytest.approx((0.1, 0.2, 0.3, 0.9))
    assert tuple(q) == pytest.approx((0.1, 0.2, 0.3, 0.9))
    assert q[3] == pytest.approx(0.9)
    assert len(q) == 4
    np.testing.assert_allclose(np.asarray(q), [0.1, 0.2, 0.3, 0.9])
    assert np.asarray(q).dtype == F32
    assert Quat() == Quat(0, 0, 0, 1)
    assert Quat.from_numpy(np.asarray(q)) == q
    assert q.glm.w == pytest.approx(0.9)  # the wrapped glm.quat keeps glm's own layout
    assert "w=0.9" in repr(q)


def test_quat_ops_match_batch_functions():
    a, b = random_quat(), random_quat()
    np.testing.assert_allclose(np.asarray(a * b), sm.quat_mul(np.asarray(a), np.asarray(b)),
                               atol=1e-6)
    v = Vec3(1.0, -2.0, 0.5)
    np.testing.assert_allclose(np.asarray(a * v), sm.quat_rotate(np.asarray(a), np.asarray(v)),
                               atol=1e-5)
    np.testing.assert_allclose(np.asarray(a.slerp(b, 0.3)),
                               sm.slerp(np.asarray(a), np.asarray(b), 0.3), atol=1e-6)
    np.testing.assert_allclose(np.asarray(a.conj()), sm.quat_conj(np.asarray(a)), atol=1e-7)
    assert (a * a.inverse()).isclose(Quat())
    np.testing.assert_allclose(np.asarray(a.to_mat4()), sm.quat_to_mat4(np.asarray(a)), atol=1e-6)
    assert a.dot(a) == pytest.approx(1, abs=1e-6)
    assert Quat(0, 0, 0, 2).normalized().length() == pytest.approx(1)


@pytest.mark.parametrize("order", sm.ORDERS)
def test_quat_from_euler_matches_batch(order):
    angles = (0.3, -1.2, 2.0)
    q = Quat.from_euler(angles, order)
    np.testing.assert_allclose(np.asarray(q), sm.quat_from_euler(np.array(angles, F32), order),
                               atol=1e-6)
    assert Quat.from_euler(q.to_euler(order), order).isclose(q)


def test_quat_from_axis_angle_and_errors():
    q = Quat.from_axis_angle((0, 0, 2), math.pi / 2)
    np.testing.assert_allclose(np.asarray(q * Vec3(1, 0, 0)), [0, 1, 0], atol=1e-6)
    with pytest.raises(ValueError, match="expected shape \\(4,\\)"):
        Quat.from_numpy([1, 2, 3])
    with pytest.raises(ValueError, match="order"):
        Quat.from_euler((0, 0, 0), "XXY")
    with pytest.raises(TypeError):
        Quat() * 2.0


def test_mat4_is_row_major_column_vector_at_the_surface():
    q = random_quat()
    m = Mat4.from_trs((1, 2, 3), q, (2, 3, 4))
    expected = sm.trs_compose([1, 2, 3], np.asarray(q), [2, 3, 4])
    np.testing.assert_allclose(np.asarray(m), expected, atol=1e-6)
    assert m[0, 3] == 1 and m[1, 3] == 2 and m[2, 3] == 3 and m[3, 3] == 1
    assert tuple(m.translation) == (1, 2, 3)
    assert Mat4.from_numpy(expected) == Mat4.from_numpy(np.asarray(Mat4.from_numpy(expected)))
    np.testing.assert_allclose(np.asarray(Mat4.from_numpy(expected)), expected)
    np.testing.assert_allclose(np.asarray(m.transposed()), expected.T, atol=1e-6)
    p = Vec3(0.5, -1, 2)
    np.testing.assert_allclose(np.asarray(m.transform_point(p)),
                               sm.transform_points(expected, np.asarray(p)), atol=1e-5)
    np.testing.assert_allclose(np.asarray(m.transform_vector(p)),
                               sm.transform_vectors(expected, np.asarray(p)), atol=1e-5)


def test_mat4_products_and_inverses():
    a = Mat4.from_trs((1, 0, 0), random_quat(), (1, 2, 1))
    b = Mat4.from_trs((0, 5, 1), random_quat())
    np.testing.assert_allclose(np.asarray(a @ b), np.asarray(a) @ np.asarray(b), atol=1e-5)
    np.testing.assert_allclose(np.asarray(a @ a.affine_inverse()), np.eye(4), atol=1e-5)
    np.testing.assert_allclose(np.asarray(a.inverse()), sm.affine_inverse(np.asarray(a)), atol=1e-5)
    assert Mat4() == Mat4.from_numpy(np.eye(4))
    assert hash(Mat4()) == hash(Mat4.from_numpy(np.eye(4)))
    with pytest.raises(ValueError, match="expected shape \\(4, 4\\)"):
        Mat4.from_numpy(np.eye(3))


def test_mat4_cameras_match_batch():
    np.testing.assert_allclose(np.asarray(Mat4.look_at((1, 2, 5), (0, 0, 0))),
                               sm.look_at([1, 2, 5], [0, 0, 0]), atol=1e-6)
    np.testing.assert_allclose(np.asarray(Mat4.perspective(1.0, 1.5, 0.1, 100.0)),
                               sm.perspective(1.0, 1.5, 0.1, 100.0), rtol=1e-6)
    np.testing.assert_allclose(np.asarray(Mat4.orthographic(-1, 1, -2, 2, 0.1, 10)),
                               sm.orthographic(-1, 1, -2, 2, 0.1, 10), rtol=1e-6)


def test_lists_of_values_convert_to_batches():
    qs = [Quat(1, 0, 0, 0), Quat()]
    batch = np.asarray(qs)
    assert batch.shape == (2, 4) and batch.dtype == F32
    np.testing.assert_array_equal(batch[1], [0, 0, 0, 1])
    assert np.asarray([Mat4(), Mat4()]).shape == (2, 4, 4)
    assert np.asarray([Vec3(1, 2, 3)] * 3).shape == (3, 3)


def test_vec3_is_glm_vec3_with_xyz_numpy_conversion():
    v = Vec3(1, 2, 3)
    assert isinstance(v, glm.vec3)
    np.testing.assert_array_equal(np.asarray(v), [1, 2, 3])
    assert Vec3(*np.array([4, 5, 6], F32)) == Vec3(4, 5, 6)


def test_a_zero_axis_gives_the_identity_quat():
    assert Quat.from_axis_angle((0, 0, 0), 1.0) == Quat()
    assert Quat.from_axis_angle((1e-20, 0, 0), 1.0) == Quat()
    assert Quat.from_axis_angle((0, 3, 0), math.pi).isclose(Quat(0, 1, 0, 0))


def test_mat4_projections_and_look_at_refuse_what_the_batch_functions_refuse():
    far = math.inf  # an infinite far plane, as sm.perspective allows
    np.testing.assert_allclose(np.asarray(Mat4.perspective(1.0, 1.5, 0.1, far)),
                               sm.perspective(1.0, 1.5, 0.1, far), rtol=1e-6)
    for args, field in [((0.0, 1, 0.1, 10), "fovy"), ((1.0, 0, 0.1, 10), "aspect"),
                        ((1.0, 1, 0.0, 10), "near"), ((1.0, 1, 1.0, 0.5), "far")]:
        with pytest.raises(ValueError, match=rf"Mat4\.perspective: {field}"):
            Mat4.perspective(*args)
    with pytest.raises(ValueError, match=r"Mat4\.orthographic: right"):
        Mat4.orthographic(1, 1, -1, 1, 0.1, 10)
    with pytest.raises(ValueError, match=r"Mat4\.orthographic: far"):
        Mat4.orthographic(-1, 1, -1, 1, 2, 2)
    with pytest.raises(ValueError, match=r"Mat4\.look_at: eye equals target"):
        Mat4.look_at((1, 2, 3), (1, 2, 3))
    with pytest.raises(ValueError, match=r"Mat4\.look_at: up is parallel"):
        Mat4.look_at((0, 0, 0), (0, 5, 0))
