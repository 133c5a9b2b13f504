"""Batch matrix operations: float32 (or float64) (..., 4, 4) for column vectors (``p' = M @ p``).

Conventions (see docs/architecture.md): translation in ``m[..., :3, 3]``, TRS compose is
``M = T @ R @ S``, projections use OpenGL clip space (camera looks down -Z, depth in [-1, 1]).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from sinewy.core.math import _kernels as k
from sinewy.core.math.vector import cross, dot, scale_rows

X, Y, Z, W = 0, 1, 2, 3


def _rotation_terms(size: int) -> list[list[tuple[float, int, int]]]:
    """Entries of the rotation matrix of a unit quaternion as sums of products q_i q_j."""
    entries = {
        (0, 0): [(1, X, X), (-1, Y, Y), (-1, Z, Z), (1, W, W)],
        (0, 1): [(2, X, Y), (-2, Z, W)],
        (0, 2): [(2, X, Z), (2, Y, W)],
        (1, 0): [(2, X, Y), (2, Z, W)],
        (1, 1): [(-1, X, X), (1, Y, Y), (-1, Z, Z), (1, W, W)],
        (1, 2): [(2, Y, Z), (-2, X, W)],
        (2, 0): [(2, X, Z), (-2, Y, W)],
        (2, 1): [(2, Y, Z), (2, X, W)],
        (2, 2): [(-1, X, X), (-1, Y, Y), (1, Z, Z), (1, W, W)],
    }
    return [entries.get((r, c), []) for r in range(size) for c in range(size)]


_MAT3 = k.products(_rotation_terms(3), 4, 4)
_MAT4 = k.products(_rotation_terms(4), 4, 4)


def _shepperd(size: int) -> np.ndarray:
    """(size * size, 16): ``rows @ it + _K_DIAGONAL`` is 4 q q^T (flattened, xyzw) of the
    rotation matrices given as flattened (size, size) rows (Shepperd's method)."""
    entries = {
        (X, X): [(1, 0, 0), (-1, 1, 1), (-1, 2, 2)],
        (Y, Y): [(-1, 0, 0), (1, 1, 1), (-1, 2, 2)],
        (Z, Z): [(-1, 0, 0), (-1, 1, 1), (1, 2, 2)],
        (W, W): [(1, 0, 0), (1, 1, 1), (1, 2, 2)],
        (X, Y): [(1, 0, 1), (1, 1, 0)],
        (X, Z): [(1, 0, 2), (1, 2, 0)],
        (Y, Z): [(1, 1, 2), (1, 2, 1)],
        (X, W): [(1, 2, 1), (-1, 1, 2)],
        (Y, W): [(1, 0, 2), (-1, 2, 0)],
        (Z, W): [(1, 1, 0), (-1, 0, 1)],
    }
    to_k = np.zeros((size * size, 16))
    for (a, b), terms in entries.items():
        for coefficient, r, c in terms:
            to_k[r * size + c, a * 4 + b] = coefficient
            to_k[r * size + c, b * 4 + a] = coefficient
    return k.typed(to_k)


def _entry(r: int, c: int) -> int:
    """Index of entry (r mod 3, c mod 3) of the 3x3 block in a flattened 4x4 row."""
    return (r % 3) * 4 + c % 3


_TO_K = {3: _shepperd(3), 4: _shepperd(4)}
_K_DIAGONAL = k.typed(np.eye(4).reshape(16))
# inverse(A) * det(A), row-major 3x3, from the cofactors of A: inv[i][j] = cof[j][i] / det
_ADJUGATE = k.products(
    [
        [(1, _entry(j + 1, i + 1), _entry(j + 2, i + 2)),
         (-1, _entry(j + 1, i + 2), _entry(j + 2, i + 1))]
        for i in range(3)
        for j in range(3)
    ],
    16,
    16,
)


def _selector(size: int, width: int, pairs: list[tuple[int, int]]) -> dict:
    """A (size, width) 0/1 matrix with ones at ``pairs``: rows @ it gathers or places entries."""
    select = np.zeros((size, width))
    for r, c in pairs:
        select[r, c] = 1
    return k.typed(select)


_ROW0 = _selector(16, 3, [(c, c) for c in range(3)])  # the first row of the 3x3 block
_PICK_T = _selector(16, 3, [(c * 4 + 3, c) for c in range(3)])  # the translation
_ADJ_COLUMN0 = _selector(9, 3, [(c * 3, c) for c in range(3)])  # adjugate's first column
_BLOCK = [(r, c) for r in range(3) for c in range(3)]
# (rows * rows) @ _COLUMN_SQUARES: squared lengths of the 3x3 block's columns
_COLUMN_SQUARES = _selector(16, 3, [(r * 4 + c, c) for r, c in _BLOCK])
_PLACE_BLOCK = _selector(9, 16, [(r * 3 + c, r * 4 + c) for r, c in _BLOCK])  # 3x3 into 4x4
_COFACTORS0 = k.products(
    [[(1, _entry(1, c + 1), _entry(2, c + 2)), (-1, _entry(1, c + 2), _entry(2, c + 1))]
     for c in range(3)],
    16,
    16,
)
# -(inverse 3x3 rows) @ t, with t read from the last column of the 4x4 rows
_NEG_INVERSE_T = k.products([[(-1, r * 3 + c, c * 4 + 3) for c in range(3)] for r in range(3)],
                            9, 16)
_ONES3 = k.typed(np.ones(3))
_ONES4 = k.typed(np.ones(4))
_AFFINE_ROW = k.typed(np.array([0, 0, 0, 1]))
# s @ _SCALE_COLUMNS scales the rotation's columns; t @ _PLACE_T puts t in the last column
_SCALE_COLUMNS = _selector(3, 16, [(c, r * 4 + c) for r, c in _BLOCK])
_PLACE_T = _selector(3, 16, [(r, r * 4 + 3) for r in range(3)])
_MATVEC3 = k.products([[(1, r * 3 + c, c) for c in range(3)] for r in range(3)], 9, 3)
_MATVEC4 = k.products([[(1, r * 4 + c, c) for c in range(3)] for r in range(3)], 16, 3)


def quat_to_mat3(q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4).

    For a non-unit q the result is the rotation of q/|q| scaled by |q|^2.
    """
    dtype = k.float_type(q)
    q = k.vectors(q, "quat_to_mat3: q", 4, dtype)
    result = k.output(out, (*q.shape[:-1], 3, 3), dtype)
    rows = q.reshape(-1, 4)
    k.bilinear(rows, rows, *_MAT3[dtype], result.reshape(-1, 9))
    return result


def quat_to_mat4(q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Homogeneous rotation matrices (..., 4, 4) of unit quaternions (..., 4)."""
    dtype = k.float_type(q)
    q = k.vectors(q, "quat_to_mat4: q", 4, dtype)
    result = k.output(out, (*q.shape[:-1], 4, 4), dtype)
    rows = q.reshape(-1, 4)
    k.bilinear(rows, rows, *_MAT4[dtype], result.reshape(-1, 16), constants=((15, 1.0),))
    return result


def mat_to_quat(m: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Unit quaternions (..., 4) of rotation matrices (..., 3, 3) or (..., 4, 4).

    Only the upper 3x3 block is read and it must be a rotation (use :func:`trs_decompose` for
    matrices with scale). Uses the largest of the four diagonal candidates, so it is accurate
    for every angle.
    """
    dtype = k.float_type(m)
    m = k.matrices(m, "mat_to_quat: m", (3, 4), dtype)
    size = m.shape[-1]
    result = k.output(out, (*m.shape[:-2], 4), dtype)
    _quat_rows(m.reshape(-1, size * size), size, result.reshape(-1, 4))
    return result


def _quat_rows(rows: np.ndarray, size: int, out: np.ndarray) -> np.ndarray:
    """Unit quaternions (n, 4) of rotations given as flattened (size, size) matrix rows."""
    dtype = out.dtype.type
    to_k, diagonal = _TO_K[size][dtype], _K_DIAGONAL[dtype]
    big = np.empty((min(out.shape[0], k.CHUNK), 16), dtype)
    for lo, hi in k.chunks(out.shape[0]):
        products = np.matmul(rows[lo:hi], to_k, out=big[: hi - lo])
        np.add(products, diagonal, out=products)  # 4 q q^T
        pivot = np.argmax(products[:, ::5], axis=1)  # the largest of 4x^2 4y^2 4z^2 4w^2
        row = np.take_along_axis(products.reshape(-1, 4, 4), pivot[:, None, None], axis=1)
        scale_rows(row[:, 0, :], out[lo:hi])  # 4 q_p q, normalised: q with q_p > 0
    return out


def transform_vectors(m: np.ndarray, v: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``m @ v`` for directions v (..., 3): the 3x3 block of m (..., 3, 3) or (..., 4, 4)."""
    dtype = k.float_type(m, v)
    m = k.matrices(m, "transform_vectors: m", (3, 4), dtype)
    v = k.vectors(v, "transform_vectors: v", 3, dtype)
    size = m.shape[-1]
    shape = k.batch_shape("transform_vectors", m.shape[:-2], v.shape[:-1])
    result = k.output(out, (*shape, 3), dtype)
    matvec = (_MATVEC3 if size == 3 else _MATVEC4)[dtype]
    k.bilinear(k.matrix_rows(m, shape), k.rows(v, shape, 3), *matvec, result.reshape(-1, 3))
    return result


def rotate_rows(q: np.ndarray, v: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Rows of vectors ``v`` (n or 1, 3) rotated by rows of unit quaternions ``q`` (n or 1, 4)
    into ``out`` (n, 3), through each chunk's rotation matrices (kept in cache)."""
    dtype = out.dtype.type
    mat3, matvec = _MAT3[dtype], _MATVEC3[dtype]
    if q.shape[0] == 1:
        matrix = k.bilinear(q, q, *mat3, np.empty((1, 9), dtype))
        return k.bilinear(matrix, v, *matvec, out)
    scratch = np.empty((min(out.shape[0], k.CHUNK), 9), dtype)
    for lo, hi in k.chunks(out.shape[0]):
        matrix = k.bilinear(q[lo:hi], q[lo:hi], *mat3, scratch[: hi - lo])
        k.bilinear(matrix, k.part(v, lo, hi), *matvec, out[lo:hi])
    return out


def transform_points(m: np.ndarray, p: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Affine ``m @ (p, 1)`` for points p (..., 3) and matrices (..., 4, 4) (no divide by w)."""
    m = k.matrices(m, "transform_points: m", (4,), k.float_type(m, p))
    result = transform_vectors(m, p, out=out)
    result += m[..., :3, 3]
    return result


def trs_compose(
    t: np.ndarray, r: np.ndarray, s: np.ndarray, out: np.ndarray | None = None
) -> np.ndarray:
    """``T @ R @ S`` (..., 4, 4) from translations (..., 3), unit quaternions (..., 4), scales."""
    dtype = k.float_type(t, r, s)
    t = k.vectors(t, "trs_compose: t", 3, dtype)
    r = k.vectors(r, "trs_compose: r", 4, dtype)
    s = k.vectors(s, "trs_compose: s", 3, dtype)
    shape = k.batch_shape("trs_compose", t.shape[:-1], r.shape[:-1], s.shape[:-1])
    result = k.output(out, (*shape, 4, 4), dtype)
    flat = result.reshape(-1, 16)
    tr, rr, sr = k.rows(t, shape, 3), k.rows(r, shape, 4), k.rows(s, shape, 3)
    mat4, scale_columns, place_t = _MAT4[dtype], _SCALE_COLUMNS[dtype], _PLACE_T[dtype]
    single_s = sr @ scale_columns if sr.shape[0] == 1 else None
    single_t = tr @ place_t if tr.shape[0] == 1 else None
    scratch = np.empty((min(flat.shape[0], k.CHUNK), 16), dtype)
    for lo, hi in k.chunks(flat.shape[0]):
        dest, work = flat[lo:hi], scratch[: hi - lo]
        rotation = k.part(rr, lo, hi)
        k.bilinear(rotation, rotation, *mat4, dest)
        if single_s is None:
            np.multiply(dest, np.matmul(sr[lo:hi], scale_columns, out=work), out=dest)
        else:
            np.multiply(dest, single_s, out=dest)
        if single_t is None:
            np.add(dest, np.matmul(tr[lo:hi], place_t, out=work), out=dest)
        else:
            np.add(dest, single_t, out=dest)
        dest[:, 15] = 1
    return result


def trs_decompose(m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(translation (..., 3), rotation (..., 4), scale (..., 3)) with ``m = T @ R @ S``.

    Shear is not representable and is dropped. A mirroring matrix (negative determinant) gets
    a negative x scale. A zero-scale axis gives an unspecified rotation about that axis.
    """
    dtype = k.float_type(m)
    m = k.matrices(m, "trs_decompose: m", (4,), dtype)
    shape = m.shape[:-2]
    translation = np.empty((*shape, 3), dtype)
    rotation = np.empty((*shape, 4), dtype)
    scale = np.empty((*shape, 3), dtype)
    flat, t_rows, r_rows, s_rows = (
        a.reshape(-1, a.shape[-1]) for a in (m.reshape(*shape, 16), translation, rotation, scale))
    column_squares, cofactors0, row0 = _COLUMN_SQUARES[dtype], _COFACTORS0[dtype], _ROW0[dtype]
    ones3, scale_columns, pick_t = _ONES3[dtype], _SCALE_COLUMNS[dtype], _PICK_T[dtype]
    m0 = min(flat.shape[0], k.CHUNK)
    work = np.empty((m0, 16), dtype)
    cofactors, first_row = np.empty((m0, 3), dtype), np.empty((m0, 3), dtype)
    one = dtype(1)
    for lo, hi in k.chunks(flat.shape[0]):
        m_rows, w = flat[lo:hi], work[: hi - lo]
        sc = s_rows[lo:hi]
        np.sqrt(np.matmul(np.multiply(m_rows, m_rows, out=w), column_squares, out=sc), out=sc)
        cof = k.bilinear(m_rows, m_rows, *cofactors0, cofactors[: hi - lo])
        first = np.matmul(m_rows, row0, out=first_row[: hi - lo])
        det = np.matmul(np.multiply(first, cof, out=cof), ones3)
        np.copysign(sc[:, 0], det, out=sc[:, 0])  # mirrored: negative x scale
        inverse_scale = np.reciprocal(np.where(sc == 0, one, sc))
        np.multiply(m_rows, np.matmul(inverse_scale, scale_columns, out=w), out=w)
        _quat_rows(w, 4, r_rows[lo:hi])
        np.matmul(m_rows, pick_t, out=t_rows[lo:hi])
    return translation, rotation, scale


def affine_inverse(m: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Inverse of affine matrices (last row 0 0 0 1), any invertible 3x3 block (scale, shear).

    ValueError names the first matrix that is not affine or whose 3x3 block is singular.
    """
    dtype = k.float_type(m)
    m = k.matrices(m, "affine_inverse: m", (4,), dtype)
    shape = m.shape[:-2]
    deviation = np.abs(m[..., 3, :] - _AFFINE_ROW[dtype])
    bad = np.matmul(deviation, _ONES4[dtype]) > 1e-6  # (a sum: faster than any(axis=-1))
    if np.any(bad):
        index = tuple(np.argwhere(np.atleast_1d(bad))[0].tolist())
        raise ValueError(f"affine_inverse: matrix {index} is not affine: last row "
                         f"{m[index][3].tolist()}, expected [0, 0, 0, 1]")
    result = k.output(out, m.shape, dtype)
    flat, dest_rows = m.reshape(-1, 16), result.reshape(-1, 16)
    adjugate_terms, adj_column0, row0 = _ADJUGATE[dtype], _ADJ_COLUMN0[dtype], _ROW0[dtype]
    ones3, neg_inverse_t = _ONES3[dtype], _NEG_INVERSE_T[dtype]
    place_block, place_t = _PLACE_BLOCK[dtype], _PLACE_T[dtype]
    m0 = min(flat.shape[0], k.CHUNK)
    adjugate, translation = np.empty((m0, 9), dtype), np.empty((m0, 3), dtype)
    first_row, cofactors = np.empty((m0, 3), dtype), np.empty((m0, 3), dtype)
    for lo, hi in k.chunks(flat.shape[0]):
        m_rows, n = flat[lo:hi], hi - lo
        inverse = k.bilinear(m_rows, m_rows, *adjugate_terms, adjugate[:n])
        cof = np.matmul(inverse, adj_column0, out=cofactors[:n])
        det = np.matmul(np.multiply(np.matmul(m_rows, row0, out=first_row[:n]), cof, out=cof),
                        ones3)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv_det = np.reciprocal(det, out=det)
        singular = ~np.isfinite(inv_det)
        if np.any(singular):
            index = np.unravel_index(lo + int(np.argmax(singular)), shape)
            raise ValueError(f"affine_inverse: matrix {tuple(int(i) for i in index)} has a "
                             "singular (or non-finite) 3x3 block")
        np.multiply(inverse, k.expand(inv_det, 9), out=inverse)
        moved = k.bilinear(inverse, m_rows, *neg_inverse_t, translation[:n])
        dest = dest_rows[lo:hi]
        np.matmul(inverse, place_block, out=dest)
        np.add(dest, np.matmul(moved, place_t), out=dest)
        dest[:, 15] = 1
    return result


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray = (0, 1, 0)) -> np.ndarray:
    """View matrices (..., 4, 4): the camera at ``eye`` looks down -Z towards ``target``.

    ValueError where eye equals target or ``up`` is parallel to the view direction.
    """
    dtype = k.float_type(eye, target, up)
    eye = k.vectors(eye, "look_at: eye", 3, dtype)
    target = k.vectors(target, "look_at: target", 3, dtype)
    up = k.vectors(up, "look_at: up", 3, dtype)
    shape = k.batch_shape("look_at", eye.shape[:-1], target.shape[:-1], up.shape[:-1])
    eye, target, up = (np.broadcast_to(a, (*shape, 3)) for a in (eye, target, up))
    forward = target - eye
    _require_nonzero(forward, "look_at: eye equals target")
    forward = _unit(forward)
    side = cross(forward, up)
    _require_nonzero(side, "look_at: up is parallel to the view direction")
    side = _unit(side)
    true_up = cross(side, forward)
    result = np.zeros((*shape, 4, 4), dtype)
    result[..., 0, :3] = side
    result[..., 1, :3] = true_up
    result[..., 2, :3] = -forward
    result[..., 0, 3] = -dot(side, eye)
    result[..., 1, 3] = -dot(true_up, eye)
    result[..., 2, 3] = dot(forward, eye)
    result[..., 3, 3] = 1
    return result


def _unit(v: np.ndarray) -> np.ndarray:
    out = np.empty(v.shape, v.dtype)
    scale_rows(np.ascontiguousarray(v).reshape(-1, 3), out.reshape(-1, 3))
    return out


def _require_nonzero(v: np.ndarray, message: str) -> None:
    small = dot(v, v) <= k.F32(1e-24)
    if np.any(small):
        index = tuple(np.argwhere(np.atleast_1d(small))[0].tolist())
        raise ValueError(f"{message} at index {index}")


def _require(ok: np.ndarray, field: str, expected: str, value: np.ndarray) -> None:
    if not np.all(ok):
        raise ValueError(f"{field}: expected {expected}, got {np.asarray(value).tolist()}")


def perspective(
    fovy: np.ndarray | float, aspect: np.ndarray | float, near: np.ndarray | float,
    far: np.ndarray | float,
) -> np.ndarray:
    """OpenGL perspective projections (..., 4, 4) float32; ``fovy`` vertical, radians.

    Maps view-space depth -near..-far to clip z/w in [-1, 1]; ``far`` may be ``inf``.
    """
    fovy, aspect, near, far = (np.asarray(a, np.float64) for a in (fovy, aspect, near, far))
    _require((fovy > 0) & (fovy < np.pi), "perspective: fovy", "0 < fovy < pi radians", fovy)
    _require(aspect > 0, "perspective: aspect", "aspect > 0", aspect)
    _require(near > 0, "perspective: near", "near > 0", near)
    _require(far > near, "perspective: far", "far > near", far)
    shape = np.broadcast_shapes(fovy.shape, aspect.shape, near.shape, far.shape)
    focal = 1 / np.tan(fovy / 2)
    infinite = np.isinf(far)
    finite_far = np.where(infinite, 2 * near, far)
    result = np.zeros((*shape, 4, 4), k.F32)
    result[..., 0, 0] = focal / aspect
    result[..., 1, 1] = focal
    result[..., 2, 2] = np.where(infinite, -1, (finite_far + near) / (near - finite_far))
    result[..., 2, 3] = np.where(infinite, -2 * near, 2 * finite_far * near / (near - finite_far))
    result[..., 3, 2] = -1
    return result


def orthographic(
    left: np.ndarray | float, right: np.ndarray | float, bottom: np.ndarray | float,
    top: np.ndarray | float, near: np.ndarray | float, far: np.ndarray | float,
) -> np.ndarray:
    """OpenGL orthographic projections (..., 4, 4) float32: the box maps to clip [-1, 1]^3,
    -Z forward."""
    left, right, bottom, top, near, far = (
        np.asarray(a, np.float64) for a in (left, right, bottom, top, near, far))
    _require(right != left, "orthographic: right", "right != left", right)
    _require(top != bottom, "orthographic: top", "top != bottom", top)
    _require(far != near, "orthographic: far", "far != near", far)
    shape = np.broadcast_shapes(*(a.shape for a in (left, right, bottom, top, near, far)))
    result = np.zeros((*shape, 4, 4), k.F32)
    result[..., 0, 0] = 2 / (right - left)
    result[..., 1, 1] = 2 / (top - bottom)
    result[..., 2, 2] = -2 / (far - near)
    result[..., 0, 3] = -(right + left) / (right - left)
    result[..., 1, 3] = -(top + bottom) / (top - bottom)
    result[..., 2, 3] = -(far + near) / (far - near)
    result[..., 3, 3] = 1
    return result


def world_matrices(
    local: np.ndarray,
    parents: np.ndarray,
    levels: np.ndarray | Sequence[tuple[int, int]],
    out: np.ndarray | None = None,
) -> np.ndarray:
    """World matrices ``world[i] = world[parents[i]] @ local[i]`` of a hierarchy in depth order,
    one batched product per depth level (``levels``: ``(L, 2)`` start/end rows, as
    ``tree.flatten`` and the asset's ``Nodes`` give them; roots have parent -1).

    ``local`` is ``(..., N, 4, 4)``: leading axes (frames, say) are carried along. The result has
    ``local``'s dtype; ``out`` may be given (not ``local`` itself). For the same arrays every
    frame, ``WorldPass`` does the set-up once."""
    local = np.asarray(local)
    return WorldPass(local, parents, levels, np.empty_like(local) if out is None else out).run()


class WorldPass:
    """``world_matrices`` from fixed ``local`` into fixed ``out`` arrays, its per-level views
    and parent rows made once: each ``run()`` is a gather of the parents' world matrices and one
    batched product per depth level (the root level a copy)."""

    def __init__(self, local: np.ndarray, parents: np.ndarray,
                 levels: np.ndarray | Sequence[tuple[int, int]], out: np.ndarray) -> None:
        if local.ndim < 3 or local.shape[-2:] != (4, 4):
            raise ValueError(f"world_matrices: local: expected shape (..., N, 4, 4), got "
                             f"{local.shape}")
        if out.shape != local.shape:
            raise ValueError(f"world_matrices: out: expected shape {local.shape}, got "
                             f"{out.shape}")
        self.world = out
        self._roots, self._levels = [], []
        for start, end in levels:
            rows = slice(int(start), int(end))
            views = (local[..., rows, :, :], out[..., rows, :, :])
            if parents[start] < 0:  # the root level
                self._roots.append(views)
            else:
                self._levels.append((np.asarray(parents[rows], np.intp), *views))

    def run(self) -> np.ndarray:
        """Compute the world matrices into ``out`` (returned)."""
        world, matmul = self.world, np.matmul
        for source, dest in self._roots:
            np.copyto(dest, source)
        for parent_rows, source, dest in self._levels:  # (take: far faster than [..., rows])
            matmul(world.take(parent_rows, axis=-3), source, out=dest)
        return world
