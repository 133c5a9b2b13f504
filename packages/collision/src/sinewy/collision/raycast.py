"""Ray casts against spheres: the nearest hit of each ray, many rays in one vectorised pass.

The spheres are put in Morton order (a space-filling curve over their centres) and cut into
groups of ``GROUP`` neighbours, each with a sphere that encloses its members. A ray is tested
against every group sphere first and against the members of the groups it meets only. A ray
starting inside a sphere does not hit that sphere (it leaves it, it does not enter it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sinewy.collision.broadphase import expand_ranges

GROUP = 32
BLOCK = 1 << 18  # ray-sphere tests at once


@dataclass(frozen=True)
class RayHit:
    """The nearest sphere a ray meets: its ``entity``, the ``distance`` along the ray (in units
    of the direction's length, which ray casts normalise) and the ``point`` where it enters."""

    entity: int
    distance: float
    point: tuple[float, float, float]


@dataclass(frozen=True)
class RayHits:
    """Batched ray casts: per ray the hit ``entity`` (-1 for none), ``distance`` (inf for none)
    and ``point`` (NaN for none); ``hit`` tells which rays met something."""

    entity: np.ndarray
    distance: np.ndarray
    point: np.ndarray

    @property
    def hit(self) -> np.ndarray:
        return self.entity >= 0

    def __len__(self) -> int:
        return len(self.entity)

    def __getitem__(self, ray: int) -> RayHit | None:
        if self.entity[ray] < 0:
            return None
        return RayHit(int(self.entity[ray]), float(self.distance[ray]),
                      tuple(float(v) for v in self.point[ray]))


def ray_distances(
    origins: np.ndarray, directions: np.ndarray, centres: np.ndarray, radii: np.ndarray,
    *, enter_only: bool = True,
) -> np.ndarray:
    """Distance along each unit ``directions[k]`` from ``origins[k]`` to sphere k (rows pair up),
    inf where it misses. ``enter_only``: a sphere around the origin is a miss; else it is met
    at 0 (the test for group spheres)."""
    m = origins - centres
    b = np.einsum("ij,ij->i", m, directions)
    c = np.einsum("ij,ij->i", m, m) - radii * radii
    disc = b * b - c
    with np.errstate(invalid="ignore"):
        root = np.sqrt(disc)
    near = -b - root
    if enter_only:
        meets = (c > 0) & (disc >= 0) & (near >= 0)
    else:
        meets = (disc >= 0) & (root - b >= 0)
        near = np.maximum(near, 0)
    return np.where(meets, near, np.inf)


class RayIndex:
    """Spheres grouped for ray casts; build it again when the spheres move."""

    def __init__(self, centres: np.ndarray, radii: np.ndarray) -> None:
        c = np.asarray(centres, np.float64).reshape(-1, 3)
        r = np.asarray(radii, np.float64).reshape(-1)
        self.order = np.argsort(_morton(c), kind="stable")
        self.centres, self.radii = c[self.order], r[self.order]
        n = len(r)
        self.starts = np.arange(0, n, GROUP)
        self.counts = np.minimum(GROUP, n - self.starts)
        if n:
            low = np.minimum.reduceat(self.centres - self.radii[:, None], self.starts)
            high = np.maximum.reduceat(self.centres + self.radii[:, None], self.starts)
            self.group_centres = (low + high) / 2
            group = np.repeat(np.arange(len(self.starts)), self.counts)
            reach = np.linalg.norm(self.centres - self.group_centres[group], axis=1) + self.radii
            self.group_radii = np.maximum.reduceat(reach, self.starts)
        else:
            self.group_centres, self.group_radii = np.zeros((0, 3)), np.zeros(0)
        self.tests = 0

    def cast(
        self, origins: np.ndarray, directions: np.ndarray, max_distance: np.ndarray,
        allowed: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """For each ray (unit directions): the index of the nearest sphere it enters within
        ``max_distance`` (-1 for none) and its distance (inf). ``allowed``: a boolean per
        sphere (in the caller's order), None for all."""
        rays = len(origins)
        best = np.full(rays, np.inf)
        index = np.full(rays, -1, np.int64)
        groups = len(self.starts)
        self.tests = 0
        if not groups or not rays:
            return index, best
        keep = None if allowed is None else np.asarray(allowed, bool)[self.order]
        block = max(1, BLOCK // groups)
        for lo in range(0, rays, block):
            ray = np.repeat(np.arange(lo, min(lo + block, rays)), groups)
            group = np.tile(np.arange(groups), len(ray) // groups)
            t = ray_distances(origins[ray], directions[ray], self.group_centres[group],
                              self.group_radii[group], enter_only=False)
            self.tests += len(ray)
            near = t <= max_distance[ray]
            near &= t < np.inf
            ray, group = ray[near], group[near]
            for start in range(0, len(ray), max(1, BLOCK // GROUP)):
                part = slice(start, start + BLOCK // GROUP)
                r, s = expand_ranges(ray[part], self.starts[group[part]],
                                     self.counts[group[part]])
                if keep is not None:
                    r, s = r[keep[s]], s[keep[s]]
                t = ray_distances(origins[r], directions[r], self.centres[s], self.radii[s])
                self.tests += len(r)
                hit = (t <= max_distance[r]) & (t < np.inf)
                r, s, t = r[hit], s[hit], t[hit]
                first = np.lexsort((t, r))  # per ray, nearest first
                r, s, t = r[first], s[first], t[first]
                lead = np.r_[True, r[1:] != r[:-1]][: len(r)]
                r, s, t = r[lead], s[lead], t[lead]
                closer = t < best[r]
                best[r[closer]] = t[closer]
                index[r[closer]] = self.order[s[closer]]
        return index, best


def _morton(centres: np.ndarray) -> np.ndarray:
    """30-bit Morton codes of the centres within their bounding box."""
    if not len(centres):
        return np.zeros(0, np.int64)
    low = centres.min(axis=0)
    span = np.maximum(centres.max(axis=0) - low, 1e-30)
    cells = np.minimum(((centres - low) / span * 1024).astype(np.int64), 1023)
    code = np.zeros(len(centres), np.int64)
    for bit in range(10):
        for axis in range(3):
            code |= ((cells[:, axis] >> bit) & 1) << (3 * bit + axis)
    return code
