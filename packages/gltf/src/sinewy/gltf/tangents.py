"""Tangents for a normal map when the file has none, in MikkTSpace's convention: per triangle
the directions of increasing u and v on the surface, summed per vertex weighted by the
corner's angle, made orthogonal to the normal (Gram-Schmidt), with the handedness ``w = +-1``
such that the bitangent is ``w * cross(normal, tangent)`` (the glTF rule). Unlike MikkTSpace
itself, vertices are not split where their tangent frames disagree."""

from __future__ import annotations

import numpy as np


def generate_tangents(positions: np.ndarray, normals: np.ndarray, uvs: np.ndarray,
                      indices: np.ndarray) -> np.ndarray:
    """Tangents ``(V, 4)`` float32 for triangles ``indices`` over the vertices (engine texture
    space: v up)."""
    triangles = np.asarray(indices, np.int64).reshape(-1, 3)
    p = np.asarray(positions, np.float64)[triangles]  # (T, 3 corners, 3)
    t = np.asarray(uvs, np.float64)[triangles]  # (T, 3, 2)
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    d1, d2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    inverse = np.where(np.abs(det) > 1e-20, 1.0 / np.where(det == 0, 1.0, det), 0.0)[:, None]
    u_dir = (e1 * d2[:, 1:] - e2 * d1[:, 1:]) * inverse
    v_dir = (e2 * d1[:, :1] - e1 * d2[:, :1]) * inverse
    count = len(positions)
    u_sum, v_sum = np.zeros((count, 3)), np.zeros((count, 3))
    for corner in range(3):
        a = p[:, (corner + 1) % 3] - p[:, corner]
        b = p[:, (corner + 2) % 3] - p[:, corner]
        cosine = np.einsum("ij,ij->i", a, b) / np.maximum(
            np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-30)
        angle = np.arccos(np.clip(cosine, -1.0, 1.0))[:, None]
        np.add.at(u_sum, triangles[:, corner], u_dir * angle)
        np.add.at(v_sum, triangles[:, corner], v_dir * angle)
    n = np.asarray(normals, np.float64)
    tangent = u_sum - n * np.einsum("ij,ij->i", n, u_sum)[:, None]
    length = np.linalg.norm(tangent, axis=1, keepdims=True)
    # No usable UV gradient: any direction perpendicular to the normal.
    fallback = np.cross(n, np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]]))
    fallback /= np.maximum(np.linalg.norm(fallback, axis=1, keepdims=True), 1e-30)
    tangent = np.where(length > 1e-12, tangent / np.maximum(length, 1e-30), fallback)
    handedness = np.where(np.einsum("ij,ij->i", np.cross(n, tangent), v_sum) < 0, -1.0, 1.0)
    return np.column_stack([tangent, handedness]).astype(np.float32)
