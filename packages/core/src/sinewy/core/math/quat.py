"""Batch quaternion operations; quaternions are float32 (or float64) (..., 4) stored x, y, z, w.

``quat_mul(a, b)`` is the Hamilton product: it rotates by ``b`` first, then by ``a``.
"""

from __future__ import annotations

import numpy as np
from sinewy.core.math import _kernels as k
from sinewy.core.math.matrix import quat_to_mat3, rotate_rows
from sinewy.core.math.vector import scale_rows

X, Y, Z, W = 0, 1, 2, 3
AXES = {"X": 0, "Y": 1, "Z": 2}
ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")

_MUL = k.products(
    [
        [(1, W, X), (1, X, W), (1, Y, Z), (-1, Z, Y)],
        [(1, W, Y), (-1, X, Z), (1, Y, W), (1, Z, X)],
        [(1, W, Z), (1, X, Y), (-1, Y, X), (1, Z, W)],
        [(1, W, W), (-1, X, X), (-1, Y, Y), (-1, Z, Z)],
    ],
    4,
    4,
)
_CONJ = k.typed(np.diag([-1, -1, -1, 1]))
_ONES3 = k.typed(np.ones(3))
_ONES4 = k.typed(np.ones(4))
# Below this angle (radians) slerp's weights use this angle instead, avoiding 0/0: the weights
# then differ from the exact ones by under angle^2 / 6 (2e-7 and 2e-15), which the float type
# cannot resolve anyway.
_MIN_ANGLE = {k.F32: k.F32(1e-3), k.F64: k.F64(1e-7)}


def _quats(q: object, name: str, dtype: k.FloatType) -> np.ndarray:
    return k.vectors(q, name, 4, dtype)


def quat_mul(a: np.ndarray, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Hamilton product ``a * b`` (apply ``b``, then ``a``); batch shapes broadcast."""
    dtype = k.float_type(a, b)
    a = _quats(a, "quat_mul: a", dtype)
    b = _quats(b, "quat_mul: b", dtype)
    shape = k.batch_shape("quat_mul", a.shape[:-1], b.shape[:-1])
    result = k.output(out, (*shape, 4), dtype)
    k.bilinear(k.rows(a, shape, 4), k.rows(b, shape, 4), *_MUL[dtype], result.reshape(-1, 4))
    return result


def quat_conj(q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Conjugate ``(-x, -y, -z, w)``."""
    dtype = k.float_type(q)
    q = _quats(q, "quat_conj: q", dtype)
    result = k.output(out, q.shape, dtype)
    return np.matmul(q, _CONJ[dtype], out=result)


def quat_inverse(q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Inverse ``conj(q) / |q|^2``; ValueError for a zero quaternion."""
    dtype = k.float_type(q)
    q = _quats(q, "quat_inverse: q", dtype)
    square = np.matmul(q * q, _ONES4[dtype])
    if np.any(square <= k.TINY):
        bad = np.argwhere(np.atleast_1d(square <= k.TINY))[0]
        raise ValueError(f"quat_inverse: zero quaternion at index {tuple(bad.tolist())}")
    result = quat_conj(q, out=out)
    return np.divide(result, square[..., None], out=result)


def quat_normalize(q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Unit quaternions; a zero quaternion becomes the identity (0, 0, 0, 1)."""
    dtype = k.float_type(q)
    q = _quats(q, "quat_normalize: q", dtype)
    result = k.output(out, q.shape, dtype)
    flat = result.reshape(-1, 4)
    scale_rows(q.reshape(-1, 4), flat)
    flat[np.matmul(flat * flat, _ONES4[dtype]) < 0.5] = (0, 0, 0, 1)  # rows too short to scale
    return result


def quat_rotate(q: np.ndarray, v: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Rotate vectors (..., 3) by unit quaternions (..., 4)."""
    dtype = k.float_type(q, v)
    q = _quats(q, "quat_rotate: q", dtype)
    v = k.vectors(v, "quat_rotate: v", 3, dtype)
    shape = k.batch_shape("quat_rotate", q.shape[:-1], v.shape[:-1])
    result = k.output(out, (*shape, 3), dtype)
    rotate_rows(k.rows(q, shape, 4), k.rows(v, shape, 3), result.reshape(-1, 3))
    return result


def quat_from_axis_angle(
    axis: np.ndarray, angle: np.ndarray | float, out: np.ndarray | None = None
) -> np.ndarray:
    """Rotation by ``angle`` radians about ``axis`` (normalised here; need not be unit). A zero
    axis (too short to normalise) gives the identity, as a zero angular velocity should."""
    dtype = k.float_type(axis)
    axis = k.vectors(axis, "quat_from_axis_angle: axis", 3, dtype)
    angle = k.scalars(angle, dtype)
    shape = k.batch_shape("quat_from_axis_angle", axis.shape[:-1], angle.shape)
    result = k.output(out, (*shape, 4), dtype)
    half = angle * dtype(0.5)
    unit = np.empty((*axis.shape[:-1], 3), dtype)
    scale_rows(axis.reshape(-1, 3), unit.reshape(-1, 3))
    np.multiply(unit, np.sin(half)[..., None], out=result[..., :3])
    result[..., 3] = np.cos(half)
    short = np.matmul(unit * unit, _ONES3[dtype]) < 0.5  # zero rows: scale_rows left them zero
    if np.any(short):
        result[np.broadcast_to(short, shape)] = (0, 0, 0, 1)
    return result


def quat_to_axis_angle(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(axis (..., 3), angle (...)) of unit quaternions, angle in [0, pi].

    The identity (and any angle too small to give an axis) returns the axis (1, 0, 0).
    """
    dtype = k.float_type(q)
    q = _quats(q, "quat_to_axis_angle: q", dtype)
    flip = np.where(q[..., 3:] < 0, dtype(-1), dtype(1))
    xyz = q[..., :3] * flip
    sine = np.sqrt(np.matmul(xyz * xyz, _ONES3[dtype]))
    angle = 2 * np.arctan2(sine, q[..., 3] * flip[..., 0])
    axis = np.empty_like(xyz)
    scale_rows(xyz.reshape(-1, 3), axis.reshape(-1, 3))
    axis[sine <= 1e-15] = (1, 0, 0)
    return axis, angle.astype(dtype)


def _order(order: str) -> tuple[int, int, int]:
    if not isinstance(order, str) or order.upper() not in ORDERS:
        raise ValueError(f"order: expected one of {', '.join(ORDERS)}, got {order!r}")
    return tuple(AXES[c] for c in order.upper())


def quat_from_euler(
    angles: np.ndarray, order: str = "XYZ", out: np.ndarray | None = None
) -> np.ndarray:
    """Quaternions from Euler angles (..., 3) in radians.

    ``angles[..., 0]`` is always the angle about X, ``[..., 1]`` about Y, ``[..., 2]`` about Z;
    ``order`` names the order they are applied in: ``"XYZ"`` is ``R = Rz @ Ry @ Rx``.
    """
    axes = _order(order)
    dtype = k.float_type(angles)
    angles = k.vectors(angles, "quat_from_euler: angles", 3, dtype)
    half = angles * dtype(0.5)
    sin, cos = np.sin(half), np.cos(half)
    elementary = []
    for axis in axes:
        e = np.zeros((*angles.shape[:-1], 4), dtype)
        e[..., axis] = sin[..., axis]
        e[..., 3] = cos[..., axis]
        elementary.append(e)
    first, second, third = elementary
    return quat_mul(third, quat_mul(second, first), out=out)


def quat_to_euler(q: np.ndarray, order: str = "XYZ") -> np.ndarray:
    """Euler angles (..., 3) (X, Y, Z angles, radians) of unit quaternions for ``order``.

    The middle rotation lies in [-pi/2, pi/2], the others in [-pi, pi]. At gimbal lock (middle
    angle +-pi/2) the last rotation is set to 0 and the first takes the whole turn.
    Computed in float64 (whatever the input type); the last angle is solved from what the
    first two leave (entries of size ~1, not ~cos(middle)), so the angles reproduce ``q`` near
    gimbal lock too.
    """
    i, j, kk = _order(order)
    dtype = k.float_type(q)
    q = _quats(q, "quat_to_euler: q", np.float64)
    r = quat_to_mat3(quat_normalize(q))
    # +1 for the cyclic orders XYZ YZX ZXY, -1 for the others
    e = 1.0 if (j - i) % 3 == 1 else -1.0
    cos_mid = np.hypot(r[..., kk, j], r[..., kk, kk])
    mid = np.arctan2(-e * r[..., kk, i], cos_mid)
    locked = cos_mid < 1e-9
    first = np.where(
        locked,
        np.arctan2(-e * r[..., j, kk], r[..., j, j]),
        np.arctan2(e * r[..., kk, j], r[..., kk, kk]),
    )
    # r = R_kk(last) @ R_j(mid) @ R_i(first): undo the first two, read the turn about kk
    rest = r @ np.swapaxes(_elementary(i, first), -1, -2) @ np.swapaxes(_elementary(j, mid),
                                                                        -1, -2)
    p, s = (kk + 1) % 3, (kk + 2) % 3
    last = np.where(locked, 0.0, np.arctan2(rest[..., s, p], rest[..., p, p]))
    angles = np.empty((*q.shape[:-1], 3), dtype)
    angles[..., i] = first
    angles[..., j] = mid
    angles[..., kk] = last
    return angles


def _elementary(axis: int, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) by ``angle`` about the coordinate ``axis`` (float64)."""
    p, s = (axis + 1) % 3, (axis + 2) % 3
    m = np.zeros((*angle.shape, 3, 3))
    m[..., axis, axis] = 1
    m[..., p, p] = m[..., s, s] = np.cos(angle)
    m[..., s, p] = np.sin(angle)
    m[..., p, s] = -m[..., s, p]
    return m


def _blend_inputs(name: str, q0: object, q1: object, t: object, out: np.ndarray | None):
    """Rows of q0, q1, lanes of t and the flat (n, 4) rows of the result, all of one type."""
    dtype = k.float_type(q0, q1)
    q0 = _quats(q0, f"{name}: q0", dtype)
    q1 = _quats(q1, f"{name}: q1", dtype)
    t = k.scalars(t, dtype)
    shape = k.batch_shape(name, q0.shape[:-1], q1.shape[:-1], t.shape)
    result = k.output(out, (*shape, 4), dtype)
    rows = k.rows(q0, shape, 4), k.rows(q1, shape, 4), k.lanes(t, shape)
    return result, result.reshape(-1, 4), *rows


def slerp(
    q0: np.ndarray, q1: np.ndarray, t: np.ndarray | float, out: np.ndarray | None = None
) -> np.ndarray:
    """Spherical interpolation of unit quaternions along the shorter arc.

    ``t`` is a scalar or one value per element; batch shapes broadcast. Nearly parallel pairs
    (angle below 1e-3 rad in float32, 1e-7 in float64) blend with the weights of that small
    angle, which equal lerp's to the type's precision, so there is no division by ~0.
    """
    result, flat, a, b, t = _blend_inputs("slerp", q0, q1, t, out)
    dtype = flat.dtype.type
    n = flat.shape[0]
    m0 = min(n, k.CHUNK)
    prod = np.empty((m0, 4), dtype)
    cos, angle, inv_sin, w0, w1, sign = (np.empty(m0, dtype) for _ in range(6))
    one, ones4, min_angle = dtype(1), _ONES4[dtype], _MIN_ANGLE[dtype]
    for lo, hi in k.chunks(n):
        m = hi - lo
        qa, qb, tt = k.part(a, lo, hi), k.part(b, lo, hi), k.part(t, lo, hi)
        c, th, s, u, v, sg = cos[:m], angle[:m], inv_sin[:m], w0[:m], w1[:m], sign[:m]
        p = prod[:m]
        np.matmul(np.multiply(qa, qb, out=p), ones4, out=c)
        np.copysign(one, c, out=sg)  # shorter arc: flip q1 when the dot is negative
        np.abs(c, out=c)
        np.minimum(c, one, out=c)
        np.arccos(c, out=th)
        np.maximum(th, min_angle, out=th)
        np.reciprocal(np.sin(th, out=s), out=s)
        np.multiply(th, one - tt, out=u)
        np.multiply(np.sin(u, out=u), s, out=u)
        np.multiply(th, tt, out=v)
        np.multiply(np.sin(v, out=v), s, out=v)
        np.multiply(v, sg, out=v)
        _blend(qa, qb, u, v, p, flat[lo:hi])
    return result


def nlerp(
    q0: np.ndarray, q1: np.ndarray, t: np.ndarray | float, out: np.ndarray | None = None
) -> np.ndarray:
    """Normalised linear interpolation along the shorter arc (cheaper than slerp, not uniform)."""
    result, flat, a, b, t = _blend_inputs("nlerp", q0, q1, t, out)
    dtype = flat.dtype.type
    n = flat.shape[0]
    m0 = min(n, k.CHUNK)
    prod = np.empty((m0, 4), dtype)
    w0, w1 = np.empty(m0, dtype), np.empty(m0, dtype)
    one, ones4 = dtype(1), _ONES4[dtype]
    for lo, hi in k.chunks(n):
        m = hi - lo
        qa, qb, tt = k.part(a, lo, hi), k.part(b, lo, hi), k.part(t, lo, hi)
        u, v, p = w0[:m], w1[:m], prod[:m]
        np.matmul(np.multiply(qa, qb, out=p), ones4, out=v)
        np.copysign(one, v, out=v)  # shorter arc: flip q1 when the dot is negative
        np.multiply(v, tt, out=v)
        np.subtract(one, tt, out=u)
        _blend(qa, qb, u, v, p, flat[lo:hi])
    scale_rows(flat, flat)
    return result


def _blend(qa: np.ndarray, qb: np.ndarray, u: np.ndarray, v: np.ndarray, scratch: np.ndarray,
           dest: np.ndarray) -> None:
    """``dest = u * qa + v * qb`` row-wise (per-row weights u, v; ``scratch`` like ``dest``)."""
    np.multiply(qb, k.expand(v, 4), out=scratch)
    np.multiply(qa, k.expand(u, 4), out=dest)
    np.add(dest, scratch, out=dest)
