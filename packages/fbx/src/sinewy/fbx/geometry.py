"""Mesh building blocks on plain arrays: polygon triangulation and vertex de-duplication."""

from __future__ import annotations

import numpy as np

_EPS = 1e-12


def _ear_clip(points: np.ndarray) -> list[tuple[int, int, int]]:
    """Triangulate one simple polygon ``(n, 2)`` (counter-clockwise) by ear clipping.

    Returns index triples in the polygon's winding. Degenerate or self-intersecting polygons
    still give ``n - 2`` triangles: when no ear is found the most convex corner is cut."""
    remaining = list(range(len(points)))
    triangles: list[tuple[int, int, int]] = []
    while len(remaining) > 3:
        count = len(remaining)
        best, best_area = 0, -np.inf
        for position in range(count):
            a = remaining[position - 1]
            b = remaining[position]
            c = remaining[(position + 1) % count]
            pa, pb, pc = points[a], points[b], points[c]
            area = (pb[0] - pa[0]) * (pc[1] - pa[1]) - (pb[1] - pa[1]) * (pc[0] - pa[0])
            if area > best_area:
                best, best_area = position, area
            if area <= _EPS:
                continue
            others = [i for i in remaining if i not in (a, b, c)]
            if others and _any_inside(points[others], pa, pb, pc):
                continue
            best = position
            break
        a, b, c = remaining[best - 1], remaining[best], remaining[(best + 1) % count]
        triangles.append((a, b, c))
        del remaining[best]
    triangles.append((remaining[0], remaining[1], remaining[2]))
    return triangles


def _any_inside(points: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> bool:
    """Whether any of ``points`` lies inside or on the counter-clockwise triangle abc."""

    def side(p: np.ndarray, q: np.ndarray) -> np.ndarray:
        return (q[0] - p[0]) * (points[:, 1] - p[1]) - (q[1] - p[1]) * (points[:, 0] - p[0])

    return bool(np.any((side(a, b) >= 0) & (side(b, c) >= 0) & (side(c, a) >= 0)))


def _newell_normals(polygons: np.ndarray) -> np.ndarray:
    """Normals ``(F, 3)`` of polygons given as corner positions ``(F, n, 3)`` (Newell's method)."""
    following = np.roll(polygons, -1, axis=1)
    return np.cross(polygons, following).sum(axis=1)


def _project(points: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Drop the dominant axis of ``normal`` so the polygon is counter-clockwise in 2D."""
    axis = int(np.argmax(np.abs(normal)))
    u, v = [(1, 2), (2, 0), (0, 1)][axis]
    if normal[axis] < 0:
        u, v = v, u
    return points[:, [u, v]]


def triangulate(
    corner_positions: np.ndarray, face_first: np.ndarray, face_size: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Triangulate polygons, concave ones included.

    ``corner_positions (C, 3)``: the position of every polygon corner; face ``f`` has corners
    ``face_first[f] .. face_first[f] + face_size[f] - 1``. Faces with fewer than 3 corners
    give no triangle. Returns ``(triangles (T, 3) int64 corner indices, face (T,) int64)`` in
    face order, each triangle wound like its polygon.
    """
    face_first = np.asarray(face_first, dtype=np.int64)
    face_size = np.asarray(face_size, dtype=np.int64)
    parts: list[tuple[np.ndarray, np.ndarray]] = []

    tris = np.flatnonzero(face_size == 3)
    if len(tris):
        corners = face_first[tris, None] + np.arange(3)
        parts.append((corners, tris))

    quads = np.flatnonzero(face_size == 4)
    if len(quads):
        corners = face_first[quads, None] + np.arange(4)
        p = corner_positions[corners]
        normal = _newell_normals(p)
        turn = np.cross(p - np.roll(p, 1, axis=1), np.roll(p, -1, axis=1) - p)
        reflex = np.einsum("fkc,fc->fk", turn, normal) < 0
        # A concave quad must be split along the diagonal through its reflex corner.
        diagonal13 = reflex[:, 1] | reflex[:, 3]
        order = np.where(diagonal13[:, None], [0, 1, 3, 1, 2, 3], [0, 1, 2, 0, 2, 3])
        split = np.take_along_axis(corners, order, axis=1).reshape(-1, 3)
        parts.append((split, np.repeat(quads, 2)))

    for face in np.flatnonzero(face_size > 4):
        corners = face_first[face] + np.arange(face_size[face])
        p = corner_positions[corners]
        normal = _newell_normals(p[None])[0]
        local = np.asarray(_ear_clip(_project(p, normal)), dtype=np.int64)
        parts.append((corners[local], np.full(len(local), face)))

    if not parts:
        return np.zeros((0, 3), dtype=np.int64), np.zeros(0, dtype=np.int64)
    triangles = np.concatenate([t for t, _ in parts])
    faces = np.concatenate([f for _, f in parts])
    order = np.argsort(faces, kind="stable")
    return triangles[order], faces[order]


def deduplicate(*attributes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge corners whose attributes are all bitwise equal.

    Each attribute is ``(C, ...)`` per corner. Returns ``(first (V,), vertex_of_corner (C,))``:
    the first corner of each unique vertex (vertices numbered in order of first use) and the
    vertex each corner became.
    """
    count = len(attributes[0])
    if count == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    columns = [np.ascontiguousarray(a).reshape(count, -1) for a in attributes]
    # -0.0 and 0.0 are the same value: add 0.0 to floats so their bytes agree.
    columns = [c + 0.0 if c.dtype.kind == "f" else c for c in columns]
    rows = np.concatenate([c.view(np.uint8).reshape(count, -1) for c in columns], axis=1)
    keys = np.ascontiguousarray(rows).view(np.dtype((np.void, rows.shape[1]))).ravel()
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return first[order], rank[inverse.ravel()]
