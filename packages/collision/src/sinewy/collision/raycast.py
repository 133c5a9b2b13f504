"""Ray casts against spheres: the nearest hit of each ray, many rays in one vectorised pass.

The spheres are put in Morton order (a space-filling curve over their centres) and cut into
groups of ``GROUP`` neighbours, each with a sphere that encloses its members. A ray is tested
against every group sphere first and against the members of the groups it meets only. A ray
starting inside a sphere does not hit that sphere (it leaves it, it does not enter it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sinewy.collision._arrays import expand_ranges, take

GROUP = 16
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
    origins: np.ndarray, directions: np.ndarray, centres: np.ndarray, radii: np.ndarray
) -> np.ndarray:
    """Distance along each unit ``directions[k]`` from ``origins[k]`` to where it enters sphere
    k (rows pair up), inf where it misses or starts inside."""
    m = origins - centres
    b = np.einsum("ij,ij->i", m, directions)
    c = np.einsum("ij,ij->i", m, m) - radii * radii
    disc = b * b - c
    with np.errstate(invalid="ignore"):
        near = -b - np.sqrt(disc)
    return np.where((c > 0) & (disc >= 0) & (near >= 0), near, np.inf)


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
        ray, group, entry = self._groups_met(origins, directions, max_distance)
        # nearest groups first, in rounds of doubling width: a group entered beyond a ray's
        # best hit so far cannot hold a nearer one, so most rays stop after a few groups
        order = np.lexsort((entry, ray))
        ray, group, entry = ray[order], group[order], entry[order]
        rank = np.arange(len(ray)) - np.searchsorted(ray, ray)
        low, width = 0, 1
        while len(ray):
            now = (rank < low + width) & (entry <= best[ray])
            self._members(ray[now], group[now], origins, directions, max_distance, keep, best,
                          index)
            later = ~now & (entry <= best[ray])
            ray, group, entry, rank = ray[later], group[later], entry[later], rank[later]
            low, width = low + width, 2 * width
        return index, best

    def _groups_met(
        self, origins: np.ndarray, directions: np.ndarray, max_distance: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(ray, group, entry distance) of every group sphere a ray meets within its reach:
        every ray against every group, a block of rays at a time, by broadcasting."""
        groups = len(self.starts)
        found = []
        block = max(1, BLOCK // groups)
        r2 = self.group_radii * self.group_radii
        for lo in range(0, len(origins), block):
            m = origins[lo : lo + block, None, :] - self.group_centres[None, :, :]
            b = np.einsum("rgk,rk->rg", m, directions[lo : lo + block])
            c = np.einsum("rgk,rgk->rg", m, m) - r2
            disc = b * b - c
            self.tests += disc.size
            with np.errstate(invalid="ignore"):
                root = np.sqrt(disc)
            entry = np.maximum(-b - root, 0)
            ray, group = np.nonzero((disc >= 0) & (root >= b)
                                    & (entry <= max_distance[lo : lo + block, None]))
            found.append((ray + lo, group, entry[ray, group]))
        return tuple(np.concatenate(parts) for parts in zip(*found, strict=True))

    def _members(
        self, ray: np.ndarray, group: np.ndarray, origins: np.ndarray, directions: np.ndarray,
        max_distance: np.ndarray, keep: np.ndarray | None, best: np.ndarray, index: np.ndarray,
    ) -> None:
        """Test the members of the (ray, group) pairs; keep each ray's nearest hit."""
        step = max(1, BLOCK // GROUP)
        for start in range(0, len(ray), step):
            part = slice(start, start + step)
            r, s = expand_ranges(ray[part], self.starts[group[part]], self.counts[group[part]])
            if keep is not None:
                r, s = r[keep[s]], s[keep[s]]
            t = ray_distances(take(origins, r), take(directions, r),
                              take(self.centres, s), self.radii[s])
            self.tests += len(r)
            hit = (t <= max_distance[r]) & (t < best[r])
            r, s, t = r[hit], s[hit], t[hit]
            first = np.lexsort((t, r))  # per ray, nearest first
            r, s, t = r[first], s[first], t[first]
            lead = np.r_[True, r[1:] != r[:-1]][: len(r)]
            r, s, t = r[lead], s[lead], t[lead]
            best[r] = t
            index[r] = self.order[s]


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
