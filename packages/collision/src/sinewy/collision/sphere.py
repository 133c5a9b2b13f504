"""Bounding spheres: the minimal enclosing sphere of a point set (Welzl), cached per model.

``bounding_sphere(points)`` is exact up to rounding: Welzl's incremental algorithm runs on a small
core set (the extreme points along 13 directions), every point is checked against the result in
one vectorised pass, and the farthest points outside join the core set until none is outside.
The returned float32 sphere encloses every float32 input point.

It terminates on any input: the points are first moved and scaled exactly (by powers of two)
to span about [-1, 1], so that neither tiny magnitudes (1e-155, whose squares underflow) nor a
spread of 1e-9 relative to the offset starve the arithmetic; and after ``_ROUNDS`` rounds the
sphere found so far is widened to the farthest point (a sure enclosing sphere, minimal to
rounding in practice).
"""

from __future__ import annotations

import itertools
import weakref
from typing import Any

import numpy as np
from sinewy.core.errors import SinewyError

_DIRECTIONS = np.array(
    [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0), (1, -1, 0), (1, 0, 1), (1, 0, -1), (0, 1, 1),
     (0, 1, -1), (1, 1, 1), (1, 1, -1), (1, -1, 1), (1, -1, -1)], np.float64,
)
_SLACK = 1e-10  # relative: a point this close outside the current sphere counts as inside
_ADD = 8  # outside points added to the core set per round (the farthest first)
_ROUNDS = 32  # rounds of core growth before the fallback
_FLOAT32_MAX = float(np.finfo(np.float32).max)
_EMPTY = (np.zeros(3), -1.0)

_cache: weakref.WeakKeyDictionary[Any, tuple[np.ndarray, float]] = weakref.WeakKeyDictionary()


class SphereError(SinewyError, ValueError):
    """Points that have no bounding sphere (none, the wrong shape, NaN or infinite)."""


def bounding_sphere(points: Any, *, name: str = "points") -> tuple[np.ndarray, float]:
    """The minimal enclosing sphere of ``(N, 3)`` points: (centre float32 (3,), radius)."""
    p = np.asarray(points, np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or not len(p):
        raise SphereError(f"{name}: shape {p.shape}, expected (N, 3) points with N >= 1")
    bad = ~(np.abs(p) <= _FLOAT32_MAX).all(axis=1)  # also NaN
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise SphereError(f"{name}: point {row} is {p[row].tolist()}, expected finite numbers "
                          f"within float32's range (|x| <= {_FLOAT32_MAX:.6g})")
    scaled, origin, exponent = _normalised(p)
    projections = _DIRECTIONS @ scaled.T  # (13, N): a row per direction
    core = np.unique(np.concatenate([projections.argmin(1), projections.argmax(1)]))
    np.random.default_rng(0).shuffle(core)  # Welzl's expected linear time needs a random order
    for _ in range(_ROUNDS):
        centre, r2 = _welzl(scaled[core])
        d2 = _squared_distances(scaled, centre)
        outside = np.flatnonzero(d2 > r2 * (1 + 2 * _SLACK))
        if not len(outside):
            break
        farthest = outside[np.argsort(d2[outside])[-_ADD:]]
        core = np.concatenate([farthest, core])  # new points first: they shape the sphere
    # (after the last round the radius is taken from every point: see _as_float32)
    return _as_float32(p, np.ldexp(centre, exponent) + origin)


def _normalised(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """``(p - origin) * 2**-exponent`` spanning about [-1, 1] (exact: the origin is the box
    centre rounded, the scale a power of two), with ``origin`` and ``exponent``."""
    origin = p.min(axis=0) / 2 + p.max(axis=0) / 2  # halves first: no overflow
    offset = p - origin
    extent = float(np.abs(offset).max())
    exponent = int(np.frexp(extent)[1]) if extent > 0 else 0
    return np.ldexp(offset, -exponent), origin, exponent


def _as_float32(p: np.ndarray, centre: np.ndarray) -> tuple[np.ndarray, float]:
    """The centre in float32 and the smallest float32 radius enclosing the float32 points."""
    c32 = centre.astype(np.float32)
    p32 = p.astype(np.float32).astype(np.float64)
    radius = float(np.sqrt(_squared_distances(p32, c32).max()))
    r32 = np.float32(radius)
    if float(r32) < radius:
        r32 = np.nextafter(r32, np.float32(np.inf))
    return c32, float(r32)


def _squared_distances(p: np.ndarray, centre: np.ndarray) -> np.ndarray:
    d = p - centre
    return np.einsum("ij,ij->i", d, d)


def _welzl(p: np.ndarray) -> tuple[np.ndarray, float]:
    """Minimal sphere (centre, squared radius) of the few points ``p`` (float64, shuffled)."""
    return _with_boundary(p, len(p), [])


def _with_boundary(p: np.ndarray, upto: int, boundary: list[int]) -> tuple[np.ndarray, float]:
    """Minimal sphere of ``p[:upto]`` with the points ``boundary`` on its surface.

    Incremental: while some point ``p[j]`` lies outside the sphere of ``p[:j]``, the sphere of
    ``p[:j]`` with ``p[j]`` also on the surface replaces it (the recursion is at most 4 deep).
    """
    centre, r2 = _circumsphere(p[boundary])
    if len(boundary) == 4:
        return centre, r2
    j = 0
    while j < upto:
        d2 = _squared_distances(p[j:upto], centre)
        outside = np.flatnonzero(d2 > r2 * (1 + _SLACK) + 1e-300 if r2 >= 0 else d2 >= 0)
        if not len(outside):
            break
        j += int(outside[0])
        centre, r2 = _with_boundary(p, j, [*boundary, j])
        j += 1
    return centre, r2


def _circumsphere(q: np.ndarray) -> tuple[np.ndarray, float]:
    """The smallest sphere with the 0 to 4 points ``q`` on its surface (centre, squared radius).

    Degenerate (collinear or coplanar) sets fall back to the smallest sphere through a subset
    that encloses them all."""
    n = len(q)
    if n == 0:
        return _EMPTY
    if n == 1:
        return q[0].copy(), 0.0
    if n == 2:
        centre = (q[0] + q[1]) / 2
        return centre, float(np.dot(q[0] - centre, q[0] - centre))
    a = q[1:] - q[0]
    if n == 3:
        normal = _cross(a[0], a[1])
        nn = float(np.dot(normal, normal))
        if nn > 1e-24 * float(np.dot(a[0], a[0]) * np.dot(a[1], a[1])):
            offset = (np.dot(a[1], a[1]) * _cross(normal, a[0])
                      + np.dot(a[0], a[0]) * _cross(a[1], normal)) / (2 * nn)
            return q[0] + offset, float(np.dot(offset, offset))
    elif abs(np.linalg.det(a)) > 1e-12 * np.prod(np.linalg.norm(a, axis=1)):
        offset = np.linalg.solve(2 * a, np.einsum("ij,ij->i", a, a))
        return q[0] + offset, float(np.dot(offset, offset))
    return _smallest_enclosing_subset(q)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The cross product of two 3-vectors (np.cross costs far more for one pair)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _smallest_enclosing_subset(q: np.ndarray) -> tuple[np.ndarray, float]:
    best = _EMPTY
    for size in range(2, len(q)):
        for subset in itertools.combinations(range(len(q)), size):
            centre, r2 = _circumsphere(q[list(subset)])
            encloses = _squared_distances(q, centre).max() <= r2 * (1 + _SLACK)
            if encloses and (best[1] < 0 or r2 < best[1]):
                best = (centre, r2)
    return best


def model_positions(model: Any) -> np.ndarray:
    """The vertex positions of a render ``Model``, a core asset ``Mesh`` or an ``(N, 3)`` array."""
    layout = getattr(model, "layout", None)
    if isinstance(layout, dict) and "position" in layout:  # sinewy.render.Model: interleaved
        start = 0
        for key, width in layout.items():
            if key == "position":
                return model.vertices[:, start : start + width]
            start += width
    positions = getattr(model, "positions", None)
    return np.asarray(model if positions is None else positions)


def model_sphere(model: Any) -> tuple[np.ndarray, float]:
    """The bounding sphere of ``model``'s vertices, computed once per model (a weak cache)."""
    try:
        cached = _cache.get(model)
    except TypeError:  # an array or another object without weak references: not cached
        return bounding_sphere(model_positions(model), name=_label(model))
    if cached is None:
        cached = bounding_sphere(model_positions(model), name=_label(model))
        _cache[model] = cached
    return cached[0].copy(), cached[1]


def _label(model: Any) -> str:
    name = getattr(model, "name", None)
    return f"model {name!r}" if name else "model"
