"""Mesh building blocks on plain arrays: polygon triangulation and vertex de-duplication.

Triangles and quads are split vectorised; polygons up to ``EAR_CLIP_MAX`` corners by ear
clipping; larger ones (CAD outlines with thousands of corners) in O(n log n) by a plane sweep
into y-monotone pieces, each triangulated with a stack (de Berg et al., *Computational Geometry*,
ch. 3). A large polygon that is not simple (self-intersecting, repeated points) falls back to ear
clipping up to ``FALLBACK_MAX`` corners and to a fan beyond, so no face can stall a conversion.
"""

from __future__ import annotations

from bisect import bisect_left
from itertools import pairwise

import numpy as np

_EPS = 1e-12
#: Largest polygon triangulated by ear clipping (O(n^2)); larger ones are swept.
EAR_CLIP_MAX = 32
#: Largest polygon that is not simple still ear-clipped; a larger one becomes a fan.
FALLBACK_MAX = 1000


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


class _NotSimple(Exception):
    """The sweep met a contradiction: the polygon is not simple."""


def _sweep_diagonals(points: np.ndarray) -> tuple[list[tuple[int, int]], list[int]]:
    """Diagonals that split the counter-clockwise simple polygon ``points (n, 2)`` into
    y-monotone pieces, and each corner's rank from the top (ties: left first)."""
    n = len(points)
    x, y = points[:, 0], points[:, 1]
    order = np.lexsort((x, -y))
    rank = np.empty(n, dtype=np.int64)
    rank[order] = np.arange(n)
    ring = np.arange(n)
    before, after = np.roll(ring, 1), np.roll(ring, -1)
    turn = (x - x[before]) * (y[after] - y) - (y - y[before]) * (x[after] - x)
    prev_below, next_below = (rank[before] > rank).tolist(), (rank[after] > rank).tolist()
    convex = (turn > 0).tolist()
    merge = [not (a or b or c) for a, b, c in zip(prev_below, next_below, convex, strict=True)]
    # Edge e runs from corner e to e + 1; its upper end and its direction downwards.
    downwards = rank <= rank[after]
    upper, lower = np.where(downwards, ring, after), np.where(downwards, after, ring)
    ux, uy = x[upper].tolist(), y[upper].tolist()
    dx, dy = (x[lower] - x[upper]).tolist(), (y[lower] - y[upper]).tolist()
    px, py = x.tolist(), y.tolist()
    status: list[int] = []  # the edges the sweep line crosses with the inside to their right
    helper = [0] * n
    diagonals: list[tuple[int, int]] = []

    def left_of(v: int) -> int:
        """How many edges of the status lie strictly left of corner ``v``."""
        vx, vy = px[v], py[v]
        return bisect_left(status, True,
                           key=lambda e: dx[e] * (vy - uy[e]) - dy[e] * (vx - ux[e]) <= 0)

    def edge_left(at: int, v: int) -> int:
        """The status edge just left of ``v`` (at index ``at - 1``), whose helper ``v`` becomes;
        a diagonal to a merge corner helper."""
        if at == 0:
            raise _NotSimple
        e = status[at - 1]
        if merge[helper[e]]:
            diagonals.append((v, helper[e]))
        helper[e] = v
        return e

    for v in order.tolist():
        p = v - 1 if v else n - 1
        at = left_of(v)
        if prev_below[v] and next_below[v]:  # start, or split (reflex)
            if not convex[v]:
                if at == 0:
                    raise _NotSimple
                e = status[at - 1]
                diagonals.append((v, helper[e]))
                helper[e] = v
            status.insert(at, v)
            helper[v] = v
        elif not prev_below[v]:  # the edge from above ends here: end, merge or regular
            if at == len(status) or status[at] != p:
                raise _NotSimple
            if merge[helper[p]]:
                diagonals.append((v, helper[p]))
            if next_below[v]:  # regular with the inside to its right: its edge takes p's place
                status[at] = v
                helper[v] = v
            else:
                del status[at]
                if not convex[v]:
                    edge_left(at, v)
        else:  # regular with the inside to its left
            edge_left(at, v)
    return diagonals, rank.tolist()


def _faces(points: np.ndarray, diagonals: list[tuple[int, int]]) -> list[list[int]]:
    """The corner cycles (counter-clockwise) of the pieces that ``diagonals`` cut the polygon
    into: each half-edge is followed by the next one clockwise around its end corner."""
    n = len(points)
    ring = np.arange(n)
    cut = np.asarray(diagonals, dtype=np.int64).reshape(-1, 2)
    m = len(cut)
    origin = np.concatenate([ring, np.roll(ring, -1), cut[:, 0], cut[:, 1]])
    target = np.concatenate([np.roll(ring, -1), ring, cut[:, 1], cut[:, 0]])
    twin = np.concatenate([ring + n, ring, 2 * n + m + np.arange(m), 2 * n + np.arange(m)])
    delta = points[target] - points[origin]
    order = np.lexsort((np.arctan2(delta[:, 1], delta[:, 0]), origin))
    position = np.empty(len(origin), dtype=np.int64)
    position[order] = np.arange(len(origin))
    first = np.searchsorted(origin[order], np.arange(n))[target]
    count = np.bincount(origin, minlength=n)[target]
    at = position[twin]
    following = order[np.where(at == first, first + count - 1, at - 1)].tolist()
    corner = origin.tolist()
    seen = [False] * n + [True] * n + [False] * (2 * m)  # half-edges n..2n-1: the outside
    faces = []
    for start in range(len(corner)):
        face = []
        edge = start
        while not seen[edge]:
            seen[edge] = True
            face.append(corner[edge])
            edge = following[edge]
        if face:
            if edge != start:
                raise _NotSimple
            faces.append(face)
    return faces


def _monotone_triangles(face: list[int], rank: list[int], px: list[float], py: list[float],
                        out: list[tuple[int, int, int]]) -> None:
    """Triangulate one y-monotone piece (its corners counter-clockwise) into ``out``."""
    count = len(face)
    top = min(range(count), key=lambda i: rank[face[i]])
    bottom = max(rank[v] for v in face)
    left = set()  # counter-clockwise from the top corner down to the bottom one
    i = (top + 1) % count
    while rank[face[i]] != bottom:
        left.add(face[i])
        i = (i + 1) % count
    corners = sorted(face, key=rank.__getitem__)
    stack = corners[:2]
    for j in range(2, count - 1):
        u = corners[j]
        on_left = u in left
        if on_left != (stack[-1] in left):  # the other chain: fan to the whole stack
            out += [(u, a, b) for a, b in pairwise(stack)]
            stack = [corners[j - 1], u]
            continue
        last = stack.pop()
        while stack:  # same chain: cut the corners above u that are convex
            a = stack[-1]
            turn = (px[last] - px[a]) * (py[u] - py[a]) - (py[last] - py[a]) * (px[u] - px[a])
            if not (turn > 0 if on_left else turn < 0):
                break
            out.append((a, last, u))
            last = stack.pop()
        stack += [last, u]
    out += [(corners[-1], a, b) for a, b in pairwise(stack)]


def _sweep(points: np.ndarray) -> np.ndarray:
    """Triangulate a large simple counter-clockwise polygon in O(n log n), counter-clockwise
    triangles; raises ``_NotSimple`` when it is not simple."""
    diagonals, rank = _sweep_diagonals(points)
    out: list[tuple[int, int, int]] = []
    px, py = points[:, 0].tolist(), points[:, 1].tolist()
    for face in _faces(points, diagonals):
        _monotone_triangles(face, rank, px, py, out)
    triangles = np.asarray(out, dtype=np.int64).reshape(-1, 3)
    (ax, ay), (bx, by), (cx, cy) = np.moveaxis(points[triangles], (1, 2), (0, 1))
    area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)  # twice the signed area
    triangles[area < 0] = triangles[area < 0][:, [0, 2, 1]]
    x, y = points[:, 0], points[:, 1]
    whole = float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    if len(triangles) != len(points) - 2 or abs(np.abs(area).sum() - whole) > 1e-9 * abs(whole):
        raise _NotSimple  # overlapping pieces: the sweep went wrong on a polygon that crosses
    return triangles


def _large_polygon(points: np.ndarray) -> np.ndarray:
    """Triangles of a polygon with more than ``EAR_CLIP_MAX`` corners (see the module doc)."""
    try:
        return _sweep(points)
    except _NotSimple:
        if len(points) <= FALLBACK_MAX:
            return np.asarray(_ear_clip(points), dtype=np.int64)
        rest = np.arange(1, len(points) - 1)
        return np.stack([np.zeros_like(rest), rest, rest + 1], axis=1)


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
        flat = _project(p, normal)
        local = (np.asarray(_ear_clip(flat), dtype=np.int64) if len(p) <= EAR_CLIP_MAX else
                 _large_polygon(flat))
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
