"""The 16-bit vertex encodings of the ``.snw`` layout (docs/format.md, "Vertex precision"):
octahedral snorm16 normals, unorm16 UVs within a per-mesh range, unorm16 skin weights whose
rows sum to exactly 65535. One place encodes and decodes them (the writer, the reader's lazy
float views, and the GPU path's shaders follow the same formulas)."""

from __future__ import annotations

import numpy as np

SNORM16 = 32767.0
UNORM16 = 65535.0


def _fold(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The octahedron's lower half folded over its upper half (and back: it is an involution
    on the square's corners' triangles)."""
    sign_x = np.where(x >= 0, 1.0, -1.0)
    sign_y = np.where(y >= 0, 1.0, -1.0)
    return (1.0 - np.abs(y)) * sign_x, (1.0 - np.abs(x)) * sign_y


def _unfold(codes: np.ndarray) -> np.ndarray:
    """Octahedral codes ``(V, 2)`` -> unit vectors ``(V, 3)`` float64."""
    xy = np.maximum(np.asarray(codes, dtype=np.float64).reshape(-1, 2) / SNORM16, -1.0)
    x, y = xy[:, 0], xy[:, 1]
    z = 1.0 - np.abs(x) - np.abs(y)
    fx, fy = _fold(x, y)
    below = z < 0
    n = np.stack([np.where(below, fx, x), np.where(below, fy, y), z], axis=1)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def decode_normals(codes: np.ndarray) -> np.ndarray:
    """Octahedral snorm16 ``(V, 2)`` int16 -> unit normals ``(V, 3)`` float32."""
    return _unfold(codes).astype(np.float32)


def encode_normals(normals: np.ndarray) -> np.ndarray:
    """Normals ``(V, 3)`` (any length; a zero one is taken as +Z) -> octahedral snorm16
    ``(V, 2)`` int16: of the four roundings around the exact point, the one that decodes
    closest to the normal (Cigolle et al. 2014, "precise" octahedral encoding)."""
    n = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    length = np.linalg.norm(n, axis=1, keepdims=True)
    unit = np.where(length > 0, n / np.where(length > 0, length, 1.0), [0.0, 0.0, 1.0])
    p = unit / np.abs(unit).sum(axis=1, keepdims=True)
    x, y = p[:, 0], p[:, 1]
    fx, fy = _fold(x, y)
    below = p[:, 2] < 0
    scaled = np.stack([np.where(below, fx, x), np.where(below, fy, y)], axis=1) * SNORM16
    low = np.floor(scaled)
    best = np.zeros((len(n), 2))
    best_dot = np.full(len(n), -np.inf)
    for dx in (0.0, 1.0):
        for dy in (0.0, 1.0):
            candidate = np.clip(low + np.array([dx, dy]), -SNORM16, SNORM16)
            dot = np.einsum("vc,vc->v", _unfold(candidate), unit)
            better = dot > best_dot
            best[better], best_dot[better] = candidate[better], dot[better]
    return best.astype(np.int16)


def uv_range(uvs: np.ndarray) -> np.ndarray:
    """``(min u, min v, extent u, extent v)`` float32 of UVs ``(V, 2)`` (zeros for none)."""
    uvs = np.asarray(uvs, dtype=np.float64).reshape(-1, 2)
    if not len(uvs):
        return np.zeros(4, np.float32)
    low = uvs.min(axis=0).astype(np.float32)
    return np.concatenate([low, (uvs.max(axis=0) - low).astype(np.float32)])


def encode_uvs(uvs: np.ndarray, value_range: np.ndarray) -> np.ndarray:
    """UVs ``(V, 2)`` -> unorm16 ``(V, 2)`` uint16 within ``value_range`` (``uv_range``)."""
    uvs = np.asarray(uvs, dtype=np.float64).reshape(-1, 2)
    low, extent = np.asarray(value_range[:2], np.float64), np.asarray(value_range[2:], np.float64)
    scaled = (uvs - low) / np.where(extent > 0, extent, 1.0) * UNORM16
    return np.clip(np.rint(scaled), 0, UNORM16).astype(np.uint16)


def decode_uvs(codes: np.ndarray, value_range: np.ndarray) -> np.ndarray:
    """unorm16 ``(V, 2)`` -> UVs ``(V, 2)`` float32: ``min + extent * q / 65535``."""
    low, extent = np.asarray(value_range[:2], np.float64), np.asarray(value_range[2:], np.float64)
    return (low + extent * (np.asarray(codes, np.float64) / UNORM16)).astype(np.float32)


def encode_weights(weights: np.ndarray) -> np.ndarray:
    """Non-negative weights ``(V, W)`` with positive row sums -> unorm16 ``(V, W)`` uint16
    whose rows sum to exactly 65535: each row scaled to 65535 and floored, the remainder
    given one unit at a time to its largest fractional parts (a zero weight stays zero)."""
    w = np.asarray(weights, dtype=np.float64)
    if not w.size:
        return np.zeros(w.shape, np.uint16)
    scaled = w * (UNORM16 / w.sum(axis=1, keepdims=True))
    whole = np.floor(scaled)
    remainder = (UNORM16 - whole.sum(axis=1)).astype(np.int64)
    rank = np.argsort(np.argsort(whole - scaled, axis=1, kind="stable"), axis=1)
    whole += rank < remainder[:, None]
    return whole.astype(np.uint16)


def decode_weights(codes: np.ndarray) -> np.ndarray:
    """unorm16 weights ``(V, W)`` -> float32 ``q / 65535``."""
    return (np.asarray(codes, np.float64) / UNORM16).astype(np.float32)
