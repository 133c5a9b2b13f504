"""The triangles of a ``TriangleMesh`` near each of many shapes, gathered by one walk of its
tree, for the many queries made in the same place within a frame (the character controller's
sweeps, steps and floor tests).

``Nearby(mesh, low, high)`` walks the tree once for all the boxes ``low..high`` and keeps every
(shape, triangle) pair whose boxes meet. A query then tests only its rows' pairs, culled first
by separating axes: x, y and z (the swept box), the triangle's normal and its edges' normals in
its plane (a swept capsule is the hull of its segment's end points before and after the
motion, grown by its radius: where those points lie, along one axis, farther than the radius
beyond the triangle's extent, the two cannot touch; where one parts them at the start, the
cast's start test is skipped). So a query finds what the mesh's walk finds. A row whose swept
box leaves its gathered box goes to the mesh's walk instead: a box too small costs time,
never a wrong answer.
"""

from __future__ import annotations

import numpy as np
from sinewy.collision import triangles as tri
from sinewy.collision.mesh import Contacts, MeshHits, TriangleMesh, _nearest

SLACK = 1e-6  # world units every cull keeps to spare against rounding


class Nearby:
    """Every triangle of ``mesh`` whose box meets the box ``low..high`` ``(N, 3)`` of each of
    ``N`` shapes. Queries name their shapes by ``rows`` (distinct indices into the ``N``)."""

    def __init__(self, mesh: TriangleMesh, low: np.ndarray, high: np.ndarray) -> None:
        self.mesh, self.low, self.high = mesh, low, high
        shape, triangle = mesh._overlapping(low - SLACK, high + SLACK)
        axes, a_low, a_high = mesh._axes()
        meets = ((a_low[triangle, :3] <= high[shape] + SLACK)
                 & (a_high[triangle, :3] >= low[shape] - SLACK)).all(1)
        self.shape, self.triangle = shape[meets], triangle[meets]
        t = self.triangle
        self.axes = np.ascontiguousarray(axes[t].transpose(2, 0, 1))  # (3, pairs, 7)
        self.a_low, self.a_high = a_low[t], a_high[t]
        self.corners = mesh._corners(t)

    def capsule_cast(self, rows: np.ndarray, p: np.ndarray, q: np.ndarray, r: np.ndarray,
                     m: np.ndarray) -> MeshHits:
        """``TriangleMesh.capsule_cast`` of the capsules ``p..q`` (radii ``r``) moving by
        ``m``, row ``i`` being shape ``rows[i]``."""
        k, pair, out, apart = self._pairs(rows, p, q, r, m)
        t = tri.capsule_cast(p[k], q[k], m[k], r[k], *(c[pair] for c in self.corners),
                             apart=apart)
        self.mesh.tests = len(k)
        best, which = np.ones(len(p)), np.full(len(p), -1, np.int64)
        _nearest(k, self.triangle[pair], t, best, which)
        if len(out):
            hits = self.mesh.capsule_cast(p[out], q[out], r[out], m[out])
            which[out] = hits.triangle
            best[out] = np.where(hits.hit, hits.fraction, 1.0)
        return self.mesh._cast_hits(which, best, p, q, m, r)

    def capsule_contacts(self, rows: np.ndarray, p: np.ndarray, q: np.ndarray, r: np.ndarray
                         ) -> Contacts:
        """``TriangleMesh.capsule_contacts``, row ``i`` being shape ``rows[i]`` (a sphere is a
        capsule with ``p == q``); contacts come by row, then triangle."""
        k, pair, out, _ = self._pairs(rows, p, q, r, np.zeros_like(p))
        found = self.mesh._touching(p, q, r, k, self.triangle[pair])
        self.mesh.tests = len(k)
        if len(out):
            more = self.mesh.capsule_contacts(p[out], q[out], r[out])
            found = Contacts(*(np.concatenate([a, b]) for a, b in zip(
                (found.shape, found.triangle, found.depth, found.normal, found.point),
                (out[more.shape], more.triangle, more.depth, more.normal, more.point),
                strict=True)))
        order = np.lexsort((found.triangle, found.shape))
        return Contacts(found.shape[order], found.triangle[order], found.depth[order],
                        found.normal[order], found.point[order])

    def _pairs(self, rows: np.ndarray, p: np.ndarray, q: np.ndarray, r: np.ndarray,
               m: np.ndarray) -> tuple[np.ndarray, ...]:
        """For capsules ``p..q`` (radii ``r``) moving by ``m``, row ``i`` being shape
        ``rows[i]``: the (row, pair) of every pair no axis separates, the rows whose swept
        box leaves their gathered one, and per pair whether an axis parts them at the
        start."""
        low = np.minimum(p, q) + np.minimum(m, 0) - r[:, None]
        high = np.maximum(p, q) + np.maximum(m, 0) + r[:, None]
        inside = (low >= self.low[rows]).all(1) & (high <= self.high[rows]).all(1)
        slot = np.full(len(self.low), -1, np.int64)
        slot[rows[inside]] = np.flatnonzero(inside)
        k = slot[self.shape]
        pair = np.flatnonzero(k >= 0)
        if len(pair) == len(k):  # every pair (the usual query of all shapes): no copies
            x, y, z = self.axes
            a_low, a_high = self.a_low, self.a_high
        else:
            k = k[pair]
            x, y, z = self.axes[:, pair]
            a_low, a_high = self.a_low[pair], self.a_high[pair]

        def along(v: np.ndarray) -> np.ndarray:  # (K, 7): v's row of each pair on its axes
            v = v[k]
            return x * v[:, 0:1] + y * v[:, 1:2] + z * v[:, 2:3]

        start, end, motion = along(p), along(q), along(m)
        reach = (r[k] + SLACK)[:, None]
        low = np.minimum(start, end) - reach
        high = np.maximum(start, end) + reach
        apart = (low + np.minimum(motion, 0) > a_high) | (high + np.maximum(motion, 0) < a_low)
        may = ~apart.any(1)  # NaN (an axis of a triangle without area) never parts them
        apart_now = ((low > a_high) | (high < a_low)).any(1)[may]
        return k[may], pair[may], np.flatnonzero(~inside), apart_now
