"""Static triangle meshes with their BVH (``sinewy.core.bvh``) and batched queries on them.

Every query takes many shapes at once and walks the tree for all of them together, a level per
round: each (shape, node) pair is a slab test of the shape's motion against the node's box
grown by the shape's half extents; the pairs that reach a leaf become (shape, triangle) pairs
for the exact tests of ``triangles.py``. Nearest-hit queries keep each shape's best so far and
drop the pairs whose box is entered beyond it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from sinewy.collision import triangles as tri
from sinewy.core.bvh import build_bvh, refit_bvh
from sinewy.core.errors import SinewyError

BLOCK = 1 << 20  # (shape, triangle) pairs tested at once


class MeshError(SinewyError, ValueError):
    """A mesh or a query with bad values; the message names it and the field."""


@dataclass(frozen=True)
class MeshHits:
    """The nearest hit of each ray or cast: ``triangle`` (-1 for none), ``distance`` along the
    ray or motion in world units (inf), ``fraction`` of the motion (inf), the contact ``point``
    and the surface ``normal`` facing the shape (NaN for none)."""

    triangle: np.ndarray
    distance: np.ndarray
    fraction: np.ndarray
    point: np.ndarray
    normal: np.ndarray

    @property
    def hit(self) -> np.ndarray:
        return self.triangle >= 0

    def __len__(self) -> int:
        return len(self.triangle)


@dataclass(frozen=True)
class Contacts:
    """Overlaps of shapes with triangles, one row per (``shape``, ``triangle``) pair that
    touches: penetration ``depth`` (>= 0) along ``normal`` (unit, from the triangle towards the
    shape: moving the shape by ``depth * normal`` separates the pair) and the ``point`` on the
    triangle."""

    shape: np.ndarray
    triangle: np.ndarray
    depth: np.ndarray
    normal: np.ndarray
    point: np.ndarray

    def __len__(self) -> int:
        return len(self.shape)


def _points(value: Any, name: str, rows: int | None = None) -> np.ndarray:
    array = np.asarray(value, np.float64)
    if array.ndim == 1 and array.shape == (3,) and rows is not None:
        array = np.broadcast_to(array, (rows, 3))
    if array.ndim != 2 or array.shape[1] != 3 or (rows is not None and len(array) != rows):
        want = "(N, 3)" if rows is None else f"({rows}, 3)"
        raise MeshError(f"{name}: shape {array.shape}, expected {want}")
    if not np.isfinite(array).all():
        row = int(np.flatnonzero(~np.isfinite(array).all(axis=1))[0])
        raise MeshError(f"{name}[{row}]: {array[row].tolist()}, expected finite numbers")
    return array


def _scalars(value: Any, name: str, rows: int, *, infinite: bool = False) -> np.ndarray:
    array = np.broadcast_to(np.asarray(value, np.float64), (rows,)) if np.ndim(value) == 0 \
        else np.asarray(value, np.float64)
    if array.shape != (rows,):
        raise MeshError(f"{name}: shape {array.shape}, expected one number or {rows}")
    bad = np.isnan(array) | (array < 0) | (~np.isfinite(array) if not infinite else False)
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise MeshError(f"{name}[{row}]: {float(array[row])!r}, expected a finite number >= 0")
    return array


class TriangleMesh:
    """Triangles ``(T, 3)`` over ``positions`` ``(V, 3)`` (world space) and their BVH.

    Without ``nodes`` the tree is built here, once, and the triangles are put in its order
    (``triangle`` results index ``self.triangles``; ``self.source`` maps them back to the
    given order). With ``nodes`` (a loaded collision mesh) the triangles are already in tree
    order. ``name`` names the mesh in errors."""

    def __init__(self, positions: Any, triangles: Any, *, nodes: np.ndarray | None = None,
                 name: str = "mesh") -> None:
        self.name = name
        p = np.asarray(positions)
        if p.dtype.kind != "f" or p.ndim != 2 or p.shape[1] != 3:
            raise MeshError(f"{name}: positions {p.dtype} {p.shape}: expected floats (V, 3)")
        if not np.isfinite(p).all():
            row = int(np.flatnonzero(~np.isfinite(p).all(axis=1))[0])
            raise MeshError(f"{name}: positions[{row}]: {p[row].tolist()}, expected finite "
                            "numbers")
        self.positions = p
        t = np.asarray(triangles)
        if t.dtype.kind not in "iu" or t.size % 3 or (t.ndim == 2 and t.shape[1] != 3):
            raise MeshError(f"{name}: triangles {t.dtype} {t.shape}: expected integer "
                            "(T, 3) vertex indices")
        t = t.reshape(-1, 3)
        if len(t) and (t.min() < 0 or t.max() >= len(p)):
            raise MeshError(f"{name}: triangles index vertices {int(t.min())}..{int(t.max())}"
                            f", expected 0..{len(p) - 1}")
        if nodes is None:
            nodes, order = build_bvh(p, t)
            self.source = order
            t = t[order]
        else:
            self.source = np.arange(len(t))
        self.triangles = t
        self.nodes = nodes
        self._low, self._high = nodes["low"], nodes["high"]  # float32 views, as stored
        self._first = nodes["first"].astype(np.int64)
        self._count = nodes["count"].astype(np.int64)
        self._drop_caches()
        self.tests = 0  # exact triangle tests of the last query

    def _drop_caches(self) -> None:
        """Forget what is derived from the vertices and boxes (made again on first use)."""
        self._corner_arrays: tuple[np.ndarray, ...] | None = None
        self._signed_boxes: np.ndarray | None = None
        self._axis_arrays: tuple[np.ndarray, ...] | None = None

    @classmethod
    def from_collision_mesh(cls, mesh: Any, world: np.ndarray | None = None) -> TriangleMesh:
        """From a core ``CollisionMesh`` (its stored tree, placed by ``world``, a 4x4 matrix;
        a placed mesh builds its tree again, as rotation changes the boxes)."""
        if world is None or np.allclose(world, np.eye(4)):
            return cls(mesh.positions, mesh.triangles, nodes=mesh.bvh, name=mesh.name)
        p = np.asarray(mesh.positions, np.float64) @ world[:3, :3].T + world[:3, 3]
        return cls(p, mesh.triangles, name=mesh.name)

    def __len__(self) -> int:
        return len(self.triangles)

    def refit(self, positions: Any) -> None:
        """Move the vertices to ``positions`` (``(V, 3)``, the same triangles) and refit the
        tree's boxes in place (``sinewy.core.bvh.refit_bvh``): a moving platform or door, at
        the cost of a pass over the boxes instead of a new tree."""
        p = np.asarray(positions)
        if p.shape != self.positions.shape or p.dtype.kind != "f" or not np.isfinite(p).all():
            raise MeshError(f"{self.name}: refit positions {p.dtype} {p.shape}: expected "
                            f"finite floats {self.positions.shape}")
        if not self.nodes.flags.writeable:  # a loaded tree: refit a copy of it
            self.nodes = self.nodes.copy()
            self._low, self._high = self.nodes["low"], self.nodes["high"]
        self.positions = p
        refit_bvh(self.nodes, p, self.triangles)
        self._drop_caches()

    # the walk ------------------------------------------------------------------------------

    def _walk(self, origin: np.ndarray, motion: np.ndarray, half: np.ndarray,
              limit: np.ndarray, narrow: Any, nearest: bool) -> Any:
        """Walk the tree for every shape; ``narrow(shape, triangle) -> t`` (inf: none).
        nearest: each shape's least t and its triangle; else every (shape, triangle) pair whose
        box the shape reaches (narrow unused)."""
        shapes = len(origin)
        best = limit.astype(np.float64).copy()
        which = np.full(shapes, -1, np.int64)
        found: list[tuple[np.ndarray, np.ndarray]] = []
        self.tests = 0
        if not len(self.triangles) or not shapes:
            return (which, best) if nearest else (np.zeros(0, np.int64),) * 2
        q = np.arange(shapes)
        node = np.zeros(shapes, np.int64)
        while len(q):
            reach = best[q]
            keep = _slab(origin[q], motion[q], self._low[node] - half[q],
                         self._high[node] + half[q], reach)
            q, node = q[keep], node[keep]
            leaf = self._count[node] > 0
            sq, st = self._leaf_pairs(q[leaf], node[leaf])
            if len(sq):
                if nearest:
                    for lo in range(0, len(sq), BLOCK):
                        bq, bt = sq[lo:lo + BLOCK], st[lo:lo + BLOCK]
                        self.tests += len(bq)
                        _nearest(bq, bt, narrow(bq, bt), best, which)
                else:
                    found.append((sq, st))
            inner = ~leaf
            q = np.repeat(q[inner], 2)
            node = (self._first[node[inner]][:, None] + (0, 1)).reshape(-1)
        if nearest:
            return which, best
        if not found:
            return (np.zeros(0, np.int64),) * 2
        return tuple(np.concatenate(part) for part in zip(*found, strict=True))

    def _overlapping(self, low: np.ndarray, high: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
        """(shape, triangle) for every triangle of each leaf whose box meets the shape's box
        ``low..high``: the tree walked for all shapes at once, a level per round, each test
        one comparison of ``(low, -high)`` rows against ``(high, -low)``."""
        if not len(self.triangles) or not len(low):
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        if self._signed_boxes is None:
            self._signed_boxes = np.concatenate([self._low, -self._high], 1).astype(np.float64)
        boxes, limits = self._signed_boxes, np.concatenate([high, -low], 1)
        q = np.arange(len(low))
        node = np.zeros(len(low), np.int64)
        found = []
        while len(q):
            keep = (boxes[node] <= limits[q]).all(1)
            q, node = q[keep], node[keep]
            leaf = self._count[node] > 0
            found.append(self._leaf_pairs(q[leaf], node[leaf]))
            inner = ~leaf
            q = np.repeat(q[inner], 2)
            node = (self._first[node[inner]][:, None] + (0, 1)).reshape(-1)
        return tuple(np.concatenate(part) for part in zip(*found, strict=True))

    def _leaf_pairs(self, q: np.ndarray, leaf: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(shape, triangle) for every triangle of each (shape, leaf) pair."""
        count = self._count[leaf]
        shapes = np.repeat(q, count)
        start = np.repeat(self._first[leaf] - np.cumsum(count) + count, count)
        return shapes, start + np.arange(len(shapes))

    def _corners(self, triangle: np.ndarray) -> tuple[np.ndarray, ...]:
        """The float64 corners (a, b, c) of the triangles (all of them made on first use)."""
        if self._corner_arrays is None:
            corners = self.positions.astype(np.float64)[self.triangles]
            self._corner_arrays = corners[:, 0], corners[:, 1], corners[:, 2]
        a, b, c = self._corner_arrays
        return a[triangle], b[triangle], c[triangle]

    def _axes(self) -> tuple[np.ndarray, ...]:
        """Per triangle (made on first use, float64): seven unit axes ``(T, 7, 3)`` that may
        separate it from a shape (x, y and z, its face normal, and each edge's normal in the
        face's plane; NaN without area) and its extent along each, ``(T, 7)`` low and high
        (on x, y and z: its box)."""
        if self._axis_arrays is None:
            a, b, c = self._corners(np.arange(len(self.triangles)))
            n = tri.cross(b - a, c - a)
            own = np.stack([n] + [tri.cross(n, e - s) for s, e in ((a, b), (b, c), (c, a))], 1)
            with np.errstate(invalid="ignore", divide="ignore"):
                own /= np.linalg.norm(own, axis=2, keepdims=True)
            axes = np.concatenate([np.broadcast_to(np.eye(3), (len(a), 3, 3)), own], 1)
            along = np.matmul(axes, np.stack([a, b, c], 2))  # (T, 7 axes, 3 corners)
            self._axis_arrays = (axes, along.min(2), along.max(2))
        return self._axis_arrays

    # queries -------------------------------------------------------------------------------

    def raycast(self, origins: Any, directions: Any, max_distance: Any = np.inf) -> MeshHits:
        """The nearest triangle each ray meets within ``max_distance`` (world units; the
        directions are normalised)."""
        o = _points(origins, "ray origins")
        d = _points(directions, "ray directions", len(o))
        length = np.linalg.norm(d, axis=1)
        if (length == 0).any():
            raise MeshError(f"ray directions[{int(np.flatnonzero(length == 0)[0])}]: zero, "
                            "expected a direction")
        d = d / length[:, None]
        limit = _scalars(max_distance, "ray max_distance", len(o), infinite=True)

        def narrow(q: np.ndarray, t: np.ndarray) -> np.ndarray:
            return tri.ray_triangle(o[q], d[q], *self._corners(t))

        which, best = self._walk(o, d, np.zeros_like(o), limit, narrow, nearest=True)
        hit = which >= 0
        point = np.where(hit[:, None], o + d * np.where(hit, best, 0)[:, None], np.nan)
        normal = np.full_like(o, np.nan)
        if hit.any():
            a, b, c = self._corners(which[hit])
            n = np.cross(b - a, c - a)
            n /= np.linalg.norm(n, axis=1)[:, None]
            n *= np.where(tri.dot(n, d[hit]) > 0, -1.0, 1.0)[:, None]
            normal[hit] = n
        distance = np.where(hit, best, np.inf)
        return MeshHits(which, distance, distance, point, normal)

    def sphere_cast(self, centres: Any, radii: Any, motions: Any) -> MeshHits:
        """Spheres moving by ``motions``: where each first touches the mesh (a fraction 0
        where it overlaps at the start; a zero motion is an overlap test)."""
        o = _points(centres, "sphere centres")
        r = _scalars(radii, "sphere radii", len(o))
        m = _points(motions, "sphere motions", len(o))

        def narrow(q: np.ndarray, t: np.ndarray) -> np.ndarray:
            return tri.sphere_cast(o[q], m[q], r[q], *self._corners(t))

        which, t = self._walk(o, m, np.repeat(r[:, None], 3, 1), np.ones(len(o)), narrow, True)
        return self._cast_hits(which, t, o, o, m, r)

    def capsule_cast(self, starts: Any, ends: Any, radii: Any, motions: Any) -> MeshHits:
        """Capsules (segment ``starts..ends``, ``radii``) moving by ``motions``: as
        ``sphere_cast``."""
        p = _points(starts, "capsule starts")
        q = _points(ends, "capsule ends", len(p))
        r = _scalars(radii, "capsule radii", len(p))
        m = _points(motions, "capsule motions", len(p))

        def narrow(k: np.ndarray, t: np.ndarray) -> np.ndarray:
            return tri.capsule_cast(p[k], q[k], m[k], r[k], *self._corners(t))

        half = np.abs(q - p) / 2 + r[:, None]
        which, t = self._walk((p + q) / 2, m, half, np.ones(len(p)), narrow, True)
        return self._cast_hits(which, t, p, q, m, r)

    def _cast_hits(self, which: np.ndarray, t: np.ndarray, p: np.ndarray, q: np.ndarray,
                   m: np.ndarray, r: np.ndarray) -> MeshHits:
        hit = which >= 0
        fraction = np.where(hit, t, np.inf)
        distance = np.where(hit, np.where(hit, t, 0) * np.linalg.norm(m, axis=1), np.inf)
        point = np.full_like(p, np.nan)
        normal = np.full_like(p, np.nan)
        if hit.any():
            k = np.flatnonzero(hit)
            shift = m[k] * t[k, None]
            a, b, c = self._corners(which[k])
            on_shape, on_tri = tri.segment_triangle(p[k] + shift, q[k] + shift, a, b, c)
            point[k] = on_tri
            normal[k] = _separating(on_shape - on_tri, a, b, c, on_shape)
        return MeshHits(which, distance, fraction, point, normal)

    def closest_points(self, points: Any, max_distance: Any = np.inf
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per point the nearest triangle within ``max_distance`` (-1 for none), its
        distance (inf) and the nearest point on it (NaN)."""
        p = _points(points, "points")
        limit = _scalars(max_distance, "max_distance", len(p), infinite=True)
        triangle = np.full(len(p), -1, np.int64)
        best = limit.copy()
        if len(self.triangles):
            self._closest(p, best, triangle)
        point = np.full_like(p, np.nan)
        hit = triangle >= 0
        if hit.any():
            point[hit] = tri.closest_on_triangle(p[hit], *self._corners(triangle[hit]))
        return triangle, np.where(hit, best, np.inf), point

    def _closest(self, p: np.ndarray, best: np.ndarray, triangle: np.ndarray) -> None:
        """The walk of closest_points: a node is kept while its box is within the best,
        which starts as the distance to a leaf found by descending to the nearer child."""
        self.tests = 0
        node = np.zeros(len(p), np.int64)
        for _ in range(64):
            inner = self._count[node] == 0
            if not inner.any():
                break
            left = np.where(inner, self._first[node], 0)
            nearer = self._box_gap(p, left) <= self._box_gap(p, left + 1)
            node = np.where(inner, np.where(nearer, left, left + 1), node)
        guess = self._first[node]  # the first triangle of the leaf reached
        on = tri.closest_on_triangle(p, *self._corners(guess))
        start = np.sqrt(tri.dot(p - on, p - on))
        closer = start <= best
        best[closer], triangle[closer] = start[closer], guess[closer]
        q = np.arange(len(p))
        node = np.zeros(len(p), np.int64)
        while len(q):
            keep = self._box_gap(p[q], node) <= best[q] ** 2
            q, node = q[keep], node[keep]
            leaf = self._count[node] > 0
            sq, st = self._leaf_pairs(q[leaf], node[leaf])
            if len(sq):
                on = tri.closest_on_triangle(p[sq], *self._corners(st))
                self.tests += len(sq)
                _nearest(sq, st, np.sqrt(tri.dot(p[sq] - on, p[sq] - on)), best, triangle)
            inner = ~leaf
            q = np.repeat(q[inner], 2)
            node = (self._first[node[inner]][:, None] + (0, 1)).reshape(-1)

    def _box_gap(self, p: np.ndarray, node: np.ndarray) -> np.ndarray:
        """Squared distances of points to node boxes."""
        gap = np.maximum(np.maximum(self._low[node] - p, p - self._high[node]), 0)
        return tri.dot(gap, gap)

    def sphere_contacts(self, centres: Any, radii: Any) -> Contacts:
        """Every triangle each sphere overlaps, with depth and normal."""
        o = _points(centres, "sphere centres")
        r = _scalars(radii, "sphere radii", len(o))
        return self._contacts(o, o, r)

    def capsule_contacts(self, starts: Any, ends: Any, radii: Any) -> Contacts:
        """Every triangle each capsule overlaps, with depth and normal."""
        p = _points(starts, "capsule starts")
        q = _points(ends, "capsule ends", len(p))
        return self._contacts(p, q, _scalars(radii, "capsule radii", len(p)))

    def _contacts(self, p: np.ndarray, q: np.ndarray, r: np.ndarray) -> Contacts:
        half = np.abs(q - p) / 2 + r[:, None]
        centre = (p + q) / 2
        shape, t = self._walk(centre, np.zeros_like(p), half, np.zeros(len(p)), None, False)
        self.tests = len(shape)
        return self._touching(p, q, r, shape, t)

    def _touching(self, p: np.ndarray, q: np.ndarray, r: np.ndarray, shape: np.ndarray,
                  t: np.ndarray) -> Contacts:
        """The contacts among (``shape``, triangle ``t``) pairs of capsules ``p..q``."""
        centre = (p + q) / 2
        a, b, c = self._corners(t)
        on_shape, on_tri = tri.segment_triangle(p[shape], q[shape], a, b, c)
        gap = on_shape - on_tri
        distance = np.sqrt(tri.dot(gap, gap))
        touch = distance <= r[shape]
        normal = _separating(gap[touch], a[touch], b[touch], c[touch], on_shape[touch],
                             centre[shape[touch]])
        return Contacts(shape[touch], t[touch], r[shape[touch]] - distance[touch], normal,
                        on_tri[touch])

    def box_contacts(self, centres: Any, rotations: Any, half_extents: Any) -> Contacts:
        """Every triangle each oriented box overlaps (``rotations`` ``(N, 3, 3)`` whose
        columns are the box's axes), with the depth and normal of least penetration (the
        separating-axis test over the 13 axes)."""
        o = _points(centres, "box centres")
        rot = np.asarray(rotations, np.float64).reshape(len(o), 3, 3)
        h = _points(half_extents, "box half_extents", len(o))
        half = np.einsum("nij,nj->ni", np.abs(rot), h)
        shape, t = self._walk(o, np.zeros_like(o), half, np.zeros(len(o)), None, False)
        depth, normal, point = tri.box_triangle(o[shape], rot[shape], h[shape], *self._corners(t))
        touch = depth >= 0
        self.tests = len(shape)
        return Contacts(shape[touch], t[touch], depth[touch], normal[touch], point[touch])


def _nearest(sq: np.ndarray, st: np.ndarray, t: np.ndarray, best: np.ndarray,
             which: np.ndarray) -> None:
    """Keep in ``best`` and ``which`` each shape's least ``t`` (within ``best``) over the
    (shape ``sq``, triangle ``st``) pairs, the lowest triangle among equals."""
    better = (t <= best[sq]) & (t < np.inf)
    sq, st, t = sq[better], st[better], t[better]
    if not len(sq):
        return
    first = np.lexsort((st, t, sq))  # per shape: least t, then lowest triangle
    sq, st, t = sq[first], st[first], t[first]
    lead = np.r_[True, sq[1:] != sq[:-1]]
    sq, st, t = sq[lead], st[lead], t[lead]
    closer = (t < best[sq]) | ((t == best[sq]) & ((which[sq] < 0) | (st < which[sq])))
    best[sq[closer]], which[sq[closer]] = t[closer], st[closer]


def _separating(gap: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray,
                on_shape: np.ndarray, centre: np.ndarray | None = None) -> np.ndarray:
    """Unit normals from the triangle towards the shape: along ``gap`` where it has length,
    else the face normal turned towards ``centre`` (or ``on_shape``)."""
    length = np.linalg.norm(gap, axis=1)
    n = np.cross(b - a, c - a)
    nn = np.linalg.norm(n, axis=1)
    face = np.where(nn[:, None] > 0, n / np.where(nn > 0, nn, 1)[:, None], (0.0, 1.0, 0.0))
    towards = (on_shape if centre is None else centre) - (a + b + c) / 3
    face *= np.where(tri.dot(face, towards) < 0, -1.0, 1.0)[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        along = gap / length[:, None]
    return np.where(length[:, None] > 1e-9, along, face)


def _slab(o: np.ndarray, d: np.ndarray, low: np.ndarray, high: np.ndarray, reach: np.ndarray
          ) -> np.ndarray:
    """Whether ``o + t d`` for ``t`` in ``[0, reach]`` meets each box."""
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        t1 = (low - o) * inv
        t2 = (high - o) * inv
    inside = (o >= low) & (o <= high)
    still = d == 0
    near = np.where(still, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    far = np.where(still, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    enter = np.maximum(near.max(axis=1), 0)
    leave = np.minimum(far.min(axis=1), reach)
    return enter <= leave
