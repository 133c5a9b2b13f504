"""Shared machinery of the batch functions: input checks, output arrays and chunked kernels.

The hot kernels walk the batch in chunks of ``CHUNK`` rows so that their scratch arrays stay in
cache, and express per-row linear and bilinear maps as matrix products with small constant
matrices (BLAS on contiguous rows beats numpy's short inner loops over strided lanes).

Every function computes in one float type: float64 when an operand is a float64 array, float32
otherwise (``float_type``). The constant matrices exist in both types (``typed``), so neither
path mixes types inside a product.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

F32 = np.float32
F64 = np.float64
FloatType = type[np.float32] | type[np.float64]
CHUNK = 4096
# Squared lengths at or below this are treated as zero by the normalising functions.
TINY = F32(1e-30)


def float_type(*operands: object) -> FloatType:
    """``np.float64`` when any operand is a float64 array, else ``np.float32``.

    Only the array operands (vectors, quaternions, matrices) are passed, not the per-element
    parameters (``t``, angles), so a Python float or a float64 ``t`` keeps a float32 batch
    float32."""
    for x in operands:
        if isinstance(x, np.ndarray) and x.dtype.type is F64:
            return F64
    return F32


def typed(a: np.ndarray) -> dict[FloatType, np.ndarray]:
    """A constant in both float types, looked up by the type a function computes in."""
    return {F32: np.ascontiguousarray(a, F32), F64: np.ascontiguousarray(a, F64)}


def vectors(x: object, name: str, width: int, dtype: FloatType) -> np.ndarray:
    """``x`` as an array of ``dtype`` and shape (..., width), or ValueError naming ``name``."""
    a = np.asarray(x, dtype=dtype)
    if a.ndim == 0 or a.shape[-1] != width:
        raise ValueError(f"{name}: expected shape (..., {width}), got {a.shape}")
    return a


def matrices(
    x: object, name: str, sizes: tuple[int, ...], dtype: FloatType
) -> np.ndarray:
    """``x`` as an array of ``dtype`` and shape (..., n, n) with n in ``sizes``, or ValueError."""
    a = np.asarray(x, dtype=dtype)
    if a.ndim < 2 or a.shape[-1] != a.shape[-2] or a.shape[-1] not in sizes:
        wanted = " or ".join(f"(..., {n}, {n})" for n in sizes)
        raise ValueError(f"{name}: expected shape {wanted}, got {a.shape}")
    return a


def scalars(x: object, dtype: FloatType) -> np.ndarray:
    """``x`` as an array of ``dtype`` (any shape, broadcast against the batch)."""
    return np.asarray(x, dtype=dtype)


def batch_shape(name: str, *shapes: tuple[int, ...]) -> tuple[int, ...]:
    """The broadcast of the operands' batch shapes, or ValueError naming the function."""
    first = shapes[0]
    if all(shape == first for shape in shapes):  # the common case, without numpy's machinery
        return first
    try:
        return np.broadcast_shapes(*shapes)
    except ValueError:
        raise ValueError(f"{name}: batch shapes {list(shapes)} do not broadcast") from None


def output(
    out: np.ndarray | None, shape: tuple[int, ...], dtype: FloatType
) -> np.ndarray:
    """A fresh array of ``shape`` and ``dtype``, or ``out`` checked to be one."""
    if out is None:
        return np.empty(shape, dtype)
    if not isinstance(out, np.ndarray) or out.dtype.type is not dtype or out.shape != shape:
        got = (getattr(out, "shape", None), getattr(out, "dtype", type(out).__name__))
        raise ValueError(f"out: expected a {np.dtype(dtype).name} array of shape {shape}, "
                         f"got {got}")
    if not out.flags.c_contiguous or not out.flags.writeable:
        raise ValueError("out: expected a writeable C-contiguous array")
    return out


def rows(a: np.ndarray, shape: tuple[int, ...], width: int) -> np.ndarray:
    """``a`` as (n, width) rows over the batch ``shape``; a single element stays (1, width)."""
    if a.shape[:-1] == shape:
        return a.reshape(-1, width)
    if a.size == width:
        return a.reshape(1, width)
    return np.broadcast_to(a, (*shape, width)).reshape(-1, width)


def matrix_rows(m: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """Matrices (..., n, n) as (rows, n * n) over the batch ``shape`` (see :func:`rows`)."""
    size = m.shape[-1] * m.shape[-2]
    return rows(m.reshape(*m.shape[:-2], size), shape, size)


def lanes(t: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """A per-element scalar ``t`` as (n,) over the batch ``shape``; a single value stays (1,)."""
    if t.size == 1:
        return t.reshape(1)
    return np.broadcast_to(t, shape).reshape(-1)


def chunks(n: int) -> Iterator[tuple[int, int]]:
    """(lo, hi) row ranges of at most ``CHUNK`` rows covering ``n`` rows."""
    for lo in range(0, n, CHUNK):
        yield lo, min(n, lo + CHUNK)


def part(a: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """Rows lo:hi of ``a``, or ``a`` itself when it is a single broadcast row."""
    return a if a.shape[0] == 1 else a[lo:hi]


def bilinear(
    a: np.ndarray,
    b: np.ndarray,
    pick_a: np.ndarray,
    pick_b: np.ndarray,
    combine: np.ndarray,
    out: np.ndarray,
    constants: tuple[tuple[int, float], ...] = (),
) -> np.ndarray:
    """Row-wise ``out = ((a @ pick_a) * (b @ pick_b)) @ combine``, chunked.

    ``a`` (n or 1, i) and ``b`` (n or 1, j) are rows; ``pick_a`` (i, p) and ``pick_b`` (j, p)
    select the p products, ``combine`` (p, k) sums them into the k outputs of ``out`` (n, k).
    ``constants`` are (column, value) pairs written into every row afterwards. All arrays are
    of one float type (``out``'s).
    """
    n, p = out.shape[0], pick_a.shape[1]
    fixed_a = a @ pick_a if a.shape[0] == 1 else None
    fixed_b = b @ pick_b if b.shape[0] == 1 else None
    left = np.empty((min(n, CHUNK), p), out.dtype)
    right = np.empty_like(left)
    for lo, hi in chunks(n):
        m = hi - lo
        u = left[:m]
        ua = np.matmul(a[lo:hi], pick_a, out=u) if fixed_a is None else fixed_a
        vb = np.matmul(b[lo:hi], pick_b, out=right[:m]) if fixed_b is None else fixed_b
        np.multiply(ua, vb, out=u)
        dest = out[lo:hi]
        np.matmul(u, combine, out=dest)
        for column, value in constants:
            dest[:, column] = value
    return out


def products(
    terms: list[list[tuple[float, int, int]]], size_a: int, size_b: int
) -> dict[FloatType, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The constant matrices of :func:`bilinear` for outputs given as sums of products.

    ``terms[k]`` lists (coefficient, i, j) meaning ``coefficient * a[i] * b[j]`` in output k.
    Returns, per float type, (pick_a, pick_b, combine) with one product per distinct (i, j) pair.
    """
    pairs = sorted({(i, j) for output_terms in terms for _, i, j in output_terms})
    index = {pair: p for p, pair in enumerate(pairs)}
    pick_a = np.zeros((size_a, len(pairs)), F32)
    pick_b = np.zeros((size_b, len(pairs)), F32)
    for p, (i, j) in enumerate(pairs):
        pick_a[i, p] = 1
        pick_b[j, p] = 1
    combine = np.zeros((len(pairs), len(terms)), F32)
    for k, output_terms in enumerate(terms):
        for coefficient, i, j in output_terms:
            combine[index[i, j], k] += coefficient
    matrices = [typed(m) for m in (pick_a, pick_b, combine)]
    return {dtype: tuple(m[dtype] for m in matrices) for dtype in (F32, F64)}


def expand(values: np.ndarray, width: int) -> np.ndarray:
    """(m,) values repeated into contiguous (m, width) rows (faster than a broadcast multiply)."""
    return values.repeat(width).reshape(-1, width)
