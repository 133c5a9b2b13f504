"""Batch vector operations over the last axis of float32 (or float64) arrays."""

from __future__ import annotations

import numpy as np
from sinewy.core.math import _kernels as k

_CROSS = k.products(
    [
        [(1, 1, 2), (-1, 2, 1)],
        [(1, 2, 0), (-1, 0, 2)],
        [(1, 0, 1), (-1, 1, 0)],
    ],
    3,
    3,
)


def _same_width(name: str, a: object, b: object, dtype: k.FloatType
                ) -> tuple[np.ndarray, np.ndarray]:
    a = np.asarray(a, dtype=dtype)
    b = np.asarray(b, dtype=dtype)
    if a.ndim == 0 or b.ndim == 0 or a.shape[-1] != b.shape[-1]:
        raise ValueError(f"{name}: expected (..., n) arrays of one width, got {a.shape} and "
                         f"{b.shape}")
    return a, b


def dot(a: np.ndarray, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Dot product over the last axis: (..., n) x (..., n) -> (...)."""
    dtype = k.float_type(a, b)
    a, b = _same_width("dot", a, b, dtype)
    shape = k.batch_shape("dot", a.shape[:-1], b.shape[:-1])
    width = a.shape[-1]
    result = k.output(out, shape, dtype)
    flat = result.reshape(-1)
    ra, rb = k.rows(a, shape, width), k.rows(b, shape, width)
    ones = np.ones(width, dtype)
    scratch = np.empty((min(flat.size, k.CHUNK), width), dtype)
    for lo, hi in k.chunks(flat.size):
        prod = np.multiply(k.part(ra, lo, hi), k.part(rb, lo, hi), out=scratch[: hi - lo])
        np.matmul(prod, ones, out=flat[lo:hi])
    return result


def cross(a: np.ndarray, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Cross product of 3-vectors: (..., 3) x (..., 3) -> (..., 3)."""
    dtype = k.float_type(a, b)
    a = k.vectors(a, "cross: a", 3, dtype)
    b = k.vectors(b, "cross: b", 3, dtype)
    shape = k.batch_shape("cross", a.shape[:-1], b.shape[:-1])
    result = k.output(out, (*shape, 3), dtype)
    k.bilinear(k.rows(a, shape, 3), k.rows(b, shape, 3), *_CROSS[dtype], result.reshape(-1, 3))
    return result


def length(v: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Euclidean length over the last axis: (..., n) -> (...)."""
    result = dot(v, v, out=out)
    return np.sqrt(result, out=result)


def normalize(v: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Unit vectors along the last axis; zero vectors stay zero (no NaN)."""
    dtype = k.float_type(v)
    v = np.asarray(v, dtype=dtype)
    if v.ndim == 0:
        raise ValueError("normalize: expected shape (..., n), got a scalar")
    result = k.output(out, v.shape, dtype)
    scale_rows(v.reshape(-1, v.shape[-1]), result.reshape(-1, v.shape[-1]))
    return result


def scale_rows(v: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Rows of ``v`` (n, w) divided by their lengths into ``out`` (same float type), chunked;
    zero rows stay zero."""
    n, width = v.shape
    ones = np.ones(width, out.dtype)
    m0 = min(n, k.CHUNK)
    square = np.empty((m0, width), out.dtype)
    norm = np.empty(m0, out.dtype)
    for lo, hi in k.chunks(n):
        m = hi - lo
        rows = v[lo:hi]
        s = norm[:m]
        np.matmul(np.multiply(rows, rows, out=square[:m]), ones, out=s)
        np.maximum(s, k.TINY, out=s)
        np.sqrt(s, out=s)
        np.reciprocal(s, out=s)
        np.multiply(rows, k.expand(s, width), out=out[lo:hi])
    return out


def lerp(
    a: np.ndarray, b: np.ndarray, t: np.ndarray | float, out: np.ndarray | None = None
) -> np.ndarray:
    """``a + t * (b - a)`` with ``t`` a scalar or one value per element (batch shape)."""
    dtype = k.float_type(a, b)
    a, b = _same_width("lerp", a, b, dtype)
    t = k.scalars(t, dtype)
    width = a.shape[-1]
    shape = k.batch_shape("lerp", a.shape[:-1], b.shape[:-1], t.shape)
    result = k.output(out, (*shape, width), dtype)
    flat = result.reshape(-1, width)
    ra, rb, rt = k.rows(a, shape, width), k.rows(b, shape, width), k.lanes(t, shape)
    step = np.empty((min(flat.shape[0], k.CHUNK), width), dtype)
    for lo, hi in k.chunks(flat.shape[0]):
        qa, d = k.part(ra, lo, hi), step[: hi - lo]
        np.subtract(k.part(rb, lo, hi), qa, out=d)
        np.multiply(d, rt[0] if rt.shape[0] == 1 else k.expand(rt[lo:hi], width), out=d)
        np.add(qa, d, out=flat[lo:hi])
    return result
