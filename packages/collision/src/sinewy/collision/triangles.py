"""Exact tests of shapes against triangles, pair by pair: row ``k`` of every argument is one
(shape, triangle) pair, so a batch of any shapes and any triangles is one numpy pass.

Triangles are ``a, b, c`` ``(P, 3)`` float64; directions need not be unit (``t`` is in units of
the motion given: 0 at the start, 1 after the whole motion). A miss is ``inf``. Triangles are
two-sided; a degenerate one (a segment or a point) still collides as its edges and corners.
"""

from __future__ import annotations

import numpy as np

EPS = 1e-12
CHUNK = 1024  # pairs a stacked cast takes at once: far larger batches fall out of cache


def dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Row-wise dot products of ``(P, 3)`` arrays."""
    return u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1] + u[:, 2] * v[:, 2]


def cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Row-wise cross products of ``(P, 3)`` arrays (``np.cross`` costs several times more on
    the small batches of a tree walk)."""
    out = np.empty(np.broadcast_shapes(u.shape, v.shape))
    out[:, 0] = u[:, 1] * v[:, 2] - u[:, 2] * v[:, 1]
    out[:, 1] = u[:, 2] * v[:, 0] - u[:, 0] * v[:, 2]
    out[:, 2] = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    return out


def _clamp(x: np.ndarray) -> np.ndarray:
    """``x`` clamped to 0..1, NaN taken as 0 (ufuncs: np.clip and np.nan_to_num cost several
    times more on the small batches of a query)."""
    x = np.minimum(np.maximum(x, 0.0), 1.0)
    return np.where(x == x, x, 0.0)


def ray_triangle(o: np.ndarray, d: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray
                 ) -> np.ndarray:
    """The ``t >= 0`` at which ``o + t d`` meets the triangle's face (Moller-Trumbore, edges
    included), inf where it misses, runs parallel or the triangle has no area."""
    e1, e2 = b - a, c - a
    p = cross(d, e2)
    det = dot(e1, p)
    scale = np.sqrt(dot(e1, e1) * dot(e2, e2) * dot(d, d))
    ok = np.abs(det) > EPS * np.maximum(scale, EPS)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        s = o - a
        u = dot(s, p) * inv
        q = cross(s, e1)
        v = dot(d, q) * inv
        t = dot(e2, q) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0)
    return np.where(hit, t, np.inf)


def closest_on_triangle(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray
                        ) -> np.ndarray:
    """The point of each triangle nearest ``p`` (Ericson's regions, vectorised)."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = dot(ab, ap), dot(ac, ap)
    bp = p - b
    d3, d4 = dot(ab, bp), dot(ac, bp)
    cp = p - c
    d5, d6 = dot(ab, cp), dot(ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    denom = va + vb + vc
    with np.errstate(divide="ignore", invalid="ignore"):
        v = vb / denom
        w = vc / denom
        out = a + ab * v[:, None] + ac * w[:, None]  # inside the face
    # edges and corners, the last assignment winning where regions are decided in this order
    regions = [
        ((vc <= 0) & (d1 >= 0) & (d3 <= 0), a, ab, d1, d1 - d3),  # edge ab
        ((vb <= 0) & (d2 >= 0) & (d6 <= 0), a, ac, d2, d2 - d6),  # edge ac
        ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0), b, c - b, d4 - d3,
         (d4 - d3) + (d5 - d6)),  # edge bc
    ]
    for mask, start, edge, num, den in regions:
        with np.errstate(divide="ignore", invalid="ignore"):
            f = _clamp(num / den)
        out = np.where(mask[:, None], start + edge * f[:, None], out)
    face_bad = ~np.isfinite(out).all(axis=1) | ~(denom > 0)  # degenerate: nearest edge point
    corners = [((d1 <= 0) & (d2 <= 0), a), ((d3 >= 0) & (d4 <= d3), b),
               ((d6 >= 0) & (d5 <= d6), c)]
    for mask, corner in corners:
        out = np.where(mask[:, None], corner, out)
    if face_bad.any():
        k = np.flatnonzero(face_bad)
        out[k] = _closest_on_edges(p[k], a[k], b[k], c[k])
    return out


def _closest_on_edges(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray
                      ) -> np.ndarray:
    """The nearest point of the three edges (for triangles without area)."""
    best, best_d = None, None
    for s, e in ((a, b), (b, c), (c, a)):
        q = closest_on_segment(p, s, e)
        d = dot(p - q, p - q)
        if best is None:
            best, best_d = q, d
        else:
            closer = d < best_d
            best = np.where(closer[:, None], q, best)
            best_d = np.where(closer, d, best_d)
    return best


def closest_on_segment(p: np.ndarray, s: np.ndarray, e: np.ndarray) -> np.ndarray:
    """The point of segment ``s..e`` nearest ``p``."""
    se = e - s
    length = dot(se, se)
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(length > 0, dot(p - s, se) / length, 0)
    return s + se * _clamp(f)[:, None]


def segment_segment(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The nearest points of segments ``p1..q1`` and ``p2..q2`` (Ericson, 5.1.9)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = dot(d1, d1), dot(d2, d2), dot(d2, r)
    c, b = dot(d1, r), dot(d1, d2)
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > EPS * a * e, _clamp((b * f - c * e) / denom), 0)
        t = np.where(e > 0, (b * s + f) / e, 0)
        s = np.where(t < 0, np.where(a > 0, _clamp(-c / a), 0), s)
        s = np.where(t > 1, np.where(a > 0, _clamp((b - c) / a), 0), s)
    t = _clamp(t)
    return p1 + d1 * s[:, None], p2 + d2 * t[:, None]


def segment_triangle(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray,
                     c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The nearest points (on the segment, on the triangle) of segment ``p..q`` and each
    triangle: at an end of the segment, between it and an edge, or where it pierces the face."""
    n = len(p)
    ends = closest_on_triangle(_stack(p, q), _stack(a, a), _stack(b, b), _stack(c, c))
    on_tri = ends[:n]
    best_s, best_t = p.copy(), on_tri
    best = dot(p - on_tri, p - on_tri)
    on_seg, on_edge = segment_segment(_stack(p, p, p), _stack(q, q, q), _stack(a, b, c),
                                      _stack(b, c, a))
    candidates = [(q, ends[n:])]
    candidates += [(on_seg[k * n:(k + 1) * n], on_edge[k * n:(k + 1) * n]) for k in range(3)]
    for on_seg, on_t in candidates:
        d = dot(on_seg - on_t, on_seg - on_t)
        closer = d < best
        best = np.where(closer, d, best)
        best_s = np.where(closer[:, None], on_seg, best_s)
        best_t = np.where(closer[:, None], on_t, best_t)
    t = ray_triangle(p, q - p, a, b, c)
    pierce = t <= 1
    if pierce.any():
        point = p + (q - p) * np.where(pierce, t, 0)[:, None]
        best_s = np.where(pierce[:, None], point, best_s)
        best_t = np.where(pierce[:, None], point, best_t)
    return best_s, best_t


def ray_sphere(o: np.ndarray, d: np.ndarray, centre: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The ``t >= 0`` where ``o + t d`` first reaches distance ``r`` of ``centre`` from
    outside, inf where it does not (or starts within)."""
    m = o - centre
    a = dot(d, d)
    b = dot(m, d)
    c = dot(m, m) - r * r
    disc = b * b - a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (-b - np.sqrt(disc)) / a
    return np.where((c > 0) & (disc >= 0) & (a > 0) & (t >= 0), t, np.inf)


def ray_cylinder(o: np.ndarray, d: np.ndarray, s: np.ndarray, e: np.ndarray, r: np.ndarray
                 ) -> np.ndarray:
    """The ``t >= 0`` where ``o + t d`` first reaches distance ``r`` of segment ``s..e``'s
    interior (the side of its capsule, not the end caps), inf where it does not."""
    axis = e - s
    aa = dot(axis, axis)
    m = o - s
    with np.errstate(divide="ignore", invalid="ignore"):
        dp = d - axis * (dot(d, axis) / aa)[:, None]  # components across the axis
        mp = m - axis * (dot(m, axis) / aa)[:, None]
        qa = dot(dp, dp)
        qb = dot(mp, dp)
        qc = dot(mp, mp) - r * r
        disc = qb * qb - qa * qc
        t = (-qb - np.sqrt(disc)) / qa
        along = dot(m + d * t[:, None], axis) / aa
    ok = (aa > 0) & (qa > 0) & (qc > 0) & (disc >= 0) & (t >= 0) & (along >= 0) & (along <= 1)
    return np.where(ok, t, np.inf)


def _stack(*parts: np.ndarray) -> np.ndarray:
    """Row blocks one after another: several features of every pair tested in one pass."""
    return np.concatenate(parts)


def _least(t: np.ndarray, blocks: int) -> np.ndarray:
    """Per pair, the least of its ``blocks`` stacked results."""
    return t.reshape(blocks, -1).min(0)


def sphere_cast(o: np.ndarray, d: np.ndarray, r: np.ndarray, a: np.ndarray, b: np.ndarray,
                c: np.ndarray) -> np.ndarray:
    """The first ``t >= 0`` at which a sphere of radius ``r`` moving ``o + t d`` touches the
    triangle: 0 where it overlaps at the start, inf where it never does."""
    closest = closest_on_triangle(o, a, b, c)
    gap = o - closest
    start = dot(gap, gap) <= r * r
    return np.where(start, 0.0, _sphere_sweep(o, d, r, a, b, c))


def _sphere_sweep(o: np.ndarray, d: np.ndarray, r: np.ndarray, a: np.ndarray, b: np.ndarray,
                  c: np.ndarray) -> np.ndarray:
    """A sphere cast from outside: the first ``t`` it meets the face (moved out by ``r``
    towards the sphere), an edge (a cylinder) or a corner (a sphere), the three edges and
    the three corners stacked in one pass each."""
    n = cross(b - a, c - a)
    length = np.sqrt(dot(n, n))
    with np.errstate(divide="ignore", invalid="ignore"):
        n = n / length[:, None]
        side = np.where(dot(o - a, n) >= 0, 1.0, -1.0)
        offset = a + n * (side * r)[:, None]  # the face moved out by r towards the sphere
    outside = np.abs(dot(o - a, n)) > r  # (NaN for no area: False)
    face = np.where(outside, ray_triangle(o - offset + a, d, a, b, c), np.inf)
    o3, d3, r3 = _stack(o, o, o), _stack(d, d, d), _stack(r, r, r)
    edges = _least(ray_cylinder(o3, d3, _stack(a, b, c), _stack(b, c, a), r3), 3)
    corners = _least(ray_sphere(o3, d3, _stack(a, b, c), r3), 3)
    return np.minimum(face, np.minimum(edges, corners))


def capsule_cast(p: np.ndarray, q: np.ndarray, d: np.ndarray, r: np.ndarray, a: np.ndarray,
                 b: np.ndarray, c: np.ndarray, apart: np.ndarray | None = None) -> np.ndarray:
    """The first ``t >= 0`` at which the capsule of segment ``p..q`` and radius ``r`` moving
    by ``t d`` touches the triangle (0 where it overlaps at the start, inf for never);
    ``apart`` marks pairs already known to be apart at the start (their start test skipped).

    The first contact is an end sphere meeting the triangle, a corner of the triangle meeting
    the capsule's side (a ray from the corner, backwards, against the side), or an edge
    crossing the side (the two lines at distance ``r`` along their common normal); the two
    ends, the three corners and the three edges are each stacked into one pass (in chunks of
    ``CHUNK`` pairs, whose stacked rows stay in cache)."""
    if apart is None:
        apart = np.zeros(len(p), bool)
    if len(p) > CHUNK:
        return np.concatenate([capsule_cast(*(x[i:i + CHUNK] for x in (p, q, d, r, a, b, c,
                                                                         apart)))
                               for i in range(0, len(p), CHUNK)])
    start = np.zeros(len(p), bool)
    k = np.flatnonzero(~apart)
    if len(k):
        on_seg, on_tri = segment_triangle(p[k], q[k], a[k], b[k], c[k])
        gap = on_seg - on_tri
        start[k] = dot(gap, gap) <= r[k] * r[k]
    ends = _least(_sphere_sweep(_stack(p, q), _stack(d, d), _stack(r, r), _stack(a, a),
                                _stack(b, b), _stack(c, c)), 2)
    r3 = _stack(r, r, r)
    sides = _least(ray_cylinder(_stack(a, b, c), _stack(-d, -d, -d), _stack(p, p, p),
                                _stack(q, q, q), r3), 3)
    u = q - p
    crossing = _least(_edge_side(_stack(p, p, p), _stack(u, u, u), _stack(d, d, d), r3,
                                 _stack(a, b, c), _stack(b - a, c - b, a - c)), 3)
    return np.where(start, 0.0, np.minimum(ends, np.minimum(sides, crossing)))


def _edge_side(p: np.ndarray, u: np.ndarray, d: np.ndarray, r: np.ndarray, s: np.ndarray,
               v: np.ndarray) -> np.ndarray:
    """Segment ``p + x u`` moving by ``t d`` against edge ``s + y v``: the ``t`` where their
    distance along the common normal falls to ``r`` with both nearest points inside."""
    n = cross(u, v)
    nn = np.sqrt(dot(n, n))
    scale = np.sqrt(dot(u, u) * dot(v, v))
    with np.errstate(divide="ignore", invalid="ignore"):
        n = n / nn[:, None]
        gap = dot(p - s, n)
        rate = dot(d, n)
        t = (np.sign(gap) * r - gap) / rate
        moved = p + d * t[:, None]
        # the nearest points of the two lines at t
        w = moved - s
        uu, uv, vv = dot(u, u), dot(u, v), dot(v, v)
        wu, wv = dot(w, u), dot(w, v)
        den = uu * vv - uv * uv
        x = (uv * wv - vv * wu) / den
        y = (uu * wv - uv * wu) / den
    ok = (nn > 1e-9 * scale) & (np.abs(gap) > r) & (gap * rate < 0) & (t >= 0)
    ok &= (x >= 0) & (x <= 1) & (y >= 0) & (y <= 1)
    return np.where(ok, t, np.inf)


def box_triangle(centre: np.ndarray, rotation: np.ndarray, half: np.ndarray, a: np.ndarray,
                 b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Oriented boxes (``rotation`` columns are the axes, ``half`` extents) against
    triangles by separating axes (the 3 box axes, the face normal, the 9 edge crosses):
    ``(depth, normal, point)``, depth < 0 where an axis separates them; the normal (from the
    triangle towards the box) is the axis of least penetration; the point is the triangle's
    nearest to the box centre."""
    corners = np.stack([a, b, c], 1) - centre[:, None, :]
    local = np.einsum("nji,nkj->nki", rotation, corners)  # triangle in the box's frame
    edges = np.roll(local, -1, axis=1) - local  # (P, 3, 3): ab, bc, ca
    basis = np.broadcast_to(np.eye(3), (len(a), 3, 3))
    crosses = np.cross(basis[:, :, None, :], edges[:, None, :, :]).reshape(-1, 9, 3)
    normal = np.cross(edges[:, 0], edges[:, 1])[:, None, :]
    axes = np.concatenate([basis, normal, crosses], axis=1)  # (P, 13, 3)
    length = np.linalg.norm(axes, axis=2)
    scale = np.maximum(np.linalg.norm(edges, axis=2).max(1), 1.0)[:, None] ** 2
    usable = length > 1e-9 * scale
    with np.errstate(invalid="ignore", divide="ignore"):
        axes = axes / np.where(usable, length, 1)[..., None]
    project = np.einsum("npk,nvk->npv", axes, local)  # (P, 13 axes, 3 corners)
    reach = np.einsum("npk,nk->np", np.abs(axes), half)
    low, high = project.min(2), project.max(2)
    down, up = reach - low, high + reach  # push the box along -axis or +axis
    overlap = np.where(usable, np.minimum(down, up), np.inf)
    pick = np.argmin(overlap, 1)
    rows = np.arange(len(a))
    depth = overlap[rows, pick]
    sign = np.where(down[rows, pick] <= up[rows, pick], -1.0, 1.0)
    axis = axes[rows, pick] * sign[:, None]
    world = np.einsum("nij,nj->ni", rotation, axis)
    return depth, world, closest_on_triangle(centre, a, b, c)
