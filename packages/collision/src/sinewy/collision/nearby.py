"""The triangles of a ``TriangleMesh`` near each of many shapes, gathered by one walk of its
tree, for the many queries made in the same place within a frame (the character controller's
sweeps, steps and floor tests).

``Nearby(mesh, low, high)`` walks the tree once for all the boxes ``low..high`` and keeps every
(shape, triangle) pair whose boxes meet. A query then tests only its rows' pairs, culled first
by the query's own swept box and then by separating axes: the triangle's normal and its edges'
normals in its plane (a swept capsule is the hull of its segment's end points before and
after the motion, grown by its radius: where those points lie, along one axis, farther than
the radius beyond the triangle's extent, the two cannot touch), so it finds what the mesh's
walk finds. A row whose swept box leaves its gathered
box goes to the mesh's walk instead, so a box too small costs time, never a wrong answer.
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
        zero = np.zeros_like(low)
        shape, triangle = mesh._walk((low + high) / 2, zero, (high - low) / 2,
                                     np.zeros(len(low)), None, False)
        t_low, t_high, axes, a_low, a_high = mesh._axes()
        meets = _overlap(t_low[triangle], t_high[triangle], low[shape], high[shape])
        self.shape, self.triangle = shape[meets], triangle[meets]
        t = self.triangle
        self.t_low, self.t_high = t_low[t], t_high[t]
        self.axes, self.a_low, self.a_high = axes[t], a_low[t], a_high[t]
        self.corners = mesh._corners(t)

    def capsule_cast(self, rows: np.ndarray, p: np.ndarray, q: np.ndarray, r: np.ndarray,
                     m: np.ndarray) -> MeshHits:
        """``TriangleMesh.capsule_cast`` of the capsules ``p..q`` (radii ``r``) moving by
        ``m``, row ``i`` being shape ``rows[i]``."""
        ends = (p, q, p + m, q + m)
        low = np.minimum(np.minimum(ends[0], ends[1]), np.minimum(ends[2], ends[3]))
        high = np.maximum(np.maximum(ends[0], ends[1]), np.maximum(ends[2], ends[3]))
        k, pair, out = self._pairs(rows, low - r[:, None], high + r[:, None], ends, r)
        t = tri.capsule_cast(p[k], q[k], m[k], r[k], *(c[pair] for c in self.corners))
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
        low, high = np.minimum(p, q) - r[:, None], np.maximum(p, q) + r[:, None]
        k, pair, out = self._pairs(rows, low, high, (p, q), r)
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

    def _pairs(self, rows: np.ndarray, low: np.ndarray, high: np.ndarray,
               ends: tuple[np.ndarray, ...], r: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For a query whose row ``i`` (shape ``rows[i]``) sweeps the box ``low..high``, the
        hull of the points ``ends`` grown by ``r``: the (row, pair) of every pair it may
        touch, and the rows whose box leaves their gathered one."""
        inside = (low >= self.low[rows]).all(1) & (high <= self.high[rows]).all(1)
        slot = np.full(len(self.low), -1, np.int64)
        slot[rows[inside]] = np.flatnonzero(inside)
        k = slot[self.shape]
        pair = np.flatnonzero(k >= 0)
        k = k[pair]
        meets = _overlap(self.t_low[pair], self.t_high[pair], low[k], high[k])
        k, pair = k[meets], pair[meets]
        along = np.matmul(np.stack(ends, 1)[k], self.axes[pair].transpose(0, 2, 1))
        reach = (r[k] + SLACK)[:, None]
        apart = (along.min(1) - reach > self.a_high[pair]) | \
            (along.max(1) + reach < self.a_low[pair])
        may = ~apart.any(1)  # NaN (a triangle without area) is never apart
        return k[may], pair[may], np.flatnonzero(~inside)


def _overlap(a_low: np.ndarray, a_high: np.ndarray, b_low: np.ndarray, b_high: np.ndarray
             ) -> np.ndarray:
    """Whether boxes ``a`` and ``b`` meet, row by row (within ``SLACK``)."""
    return ((a_low <= b_high + SLACK) & (a_high >= b_low - SLACK)).all(1)
