"""The broadphase: every overlapping pair of N spheres in one vectorised pass.

Sort and sweep in grid rows: the spheres are sorted by (row, x bin), where a row is a cell of a
grid in y and z with the side of the largest sphere's diameter, and x is cut into bins of a
quarter of the largest radius. Each sphere's candidates are the spheres after it in its own row,
then the four rows of the half neighbourhood above it, each within the x bins its radius reaches:
contiguous ranges of the sorted order, found by a look-up in a table of where each (row, bin)
starts. The candidates then get the exact test, squared distance <= (sum of radii) squared, in
float64. Spheres much larger than the others would blow the cells up; they are tested against
all spheres by brute force instead. Scratch arrays are kept between calls (no allocation per
frame once they have grown), and candidates are tested in chunks of bounded size.

The pairs found are bounded too: past ``max_pairs`` (``MAX_PAIRS`` unless set) a call stops
with a ``PairLimitError`` (8000 spheres at one point are 32 million pairs: gigabytes, then a
bare ``MemoryError``); with their events a frame costs about 350 bytes per pair allowed.

Measured against scipy's cKDTree (query_pairs at the largest diameter, then the exact test) and
a brute force: ``bench/bench_collision.py``; see docs/collision.md.
"""

from __future__ import annotations

import numpy as np
from sinewy.collision._arrays import Scratch, expand_ranges, take
from sinewy.core.errors import SinewyError

BINS_PER_RADIUS = 4  # x bins per largest radius: finer bins, fewer candidates, a bigger table
LARGE = 4.0  # a sphere larger than this many times the mean radius is tested by brute force
TABLE_PER_SPHERE = 16  # the (row, bin) table holds at most this many entries per sphere
CHUNK = 1 << 17  # candidate pairs tested at once
MAX_PAIRS = 1 << 16  # overlapping pairs one call may find (each an event a frame)


class PairLimitError(SinewyError, RuntimeError):
    """More overlapping pairs than the broadphase's ``max_pairs``."""


class Broadphase:
    """Finds every pair of overlapping spheres; reusable from frame to frame (keeps scratch).

    ``tests`` is the number of sphere-sphere tests the last call made.
    """

    def __init__(self, max_pairs: int = MAX_PAIRS) -> None:
        self.tests = 0
        self.max_pairs = max_pairs
        self._found = 0
        self._scratch = Scratch()

    def pairs(self, centres: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Indices ``(i, j)``, ``i < j``, of the pairs with ``|c_i - c_j|^2 <= (r_i + r_j)^2``
        (touching counts), in no particular order."""
        n = len(radii)
        self.tests = self._found = 0
        if n < 2:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        radii64 = self._scratch.get("r64", n, np.float64)
        radii64[:] = radii
        cut = LARGE * float(radii64.mean())
        large = np.flatnonzero(radii64 > cut) if radii64.max() > cut else np.zeros(0, np.int64)
        small = np.flatnonzero(radii64 <= cut) if len(large) else None
        found = []
        if small is None or len(small) > 1:
            i, j = self._grid(centres if small is None else centres[small],
                              radii64 if small is None else radii64[small])
            found.append((i, j) if small is None else (small[i], small[j]))
        if len(large):
            found.append(self._brute(large, centres, radii64))
        i = np.concatenate([f[0] for f in found])
        j = np.concatenate([f[1] for f in found])
        return np.minimum(i, j), np.maximum(i, j)

    def _grid(self, centres: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = self._scratch
        n = len(radii)
        reach = float(radii.max())
        x, y, z = (s.get(axis, n, np.float64) for axis in "xyz")
        for k, coordinate in enumerate((x, y, z)):
            coordinate[:] = centres[:, k]  # (column by column: numpy's axis-0 min is slow)
        low = np.array([x.min(), y.min(), z.min()])
        extent = np.array([x.max(), y.max(), z.max()]) - low
        # a touch over the largest diameter (and at least a millionth of the world): rounding
        # of the cell coordinates can then never put overlapping spheres two cells apart
        cell = max(2 * reach, 1e-6 * float(extent.max()), 1e-30) * (1 + 1e-6)
        bin_width = cell / (2 * BINS_PER_RADIUS)
        while True:  # coarser cells where a sparse, wide world would make the table too big
            ny, nz = (int(e / cell) + 3 for e in extent[1:])
            bins = int(extent[0] / bin_width) + 2 * _pad(cell, bin_width) + 2
            size = ny * nz * bins
            if size <= max(TABLE_PER_SPHERE * n, 4096):
                break
            grow = (size / (TABLE_PER_SPHERE * n)) ** (1 / 3) * 1.01
            cell, bin_width = cell * grow, bin_width * grow
        pad = _pad(cell, bin_width)
        # sorted order by key = (row, x bin), rows bordered so that neighbour rows exist
        xbin = s.get("xbin", n, np.int64)
        key = s.get("key", n, np.int64)
        shifted = s.get("shifted", n, np.float64)
        within = s.get("within", n, np.float64, 2)  # where in its cell, y and z
        np.floor_divide(np.subtract(z, low[2], out=shifted), cell, out=key, casting="unsafe")
        np.subtract(shifted, key * cell, out=within[:, 1])
        key += 1
        key *= ny
        np.floor_divide(np.subtract(y, low[1], out=shifted), cell, out=xbin, casting="unsafe")
        np.subtract(shifted, xbin * cell, out=within[:, 0])
        key += xbin
        key += 1
        key *= bins
        np.floor_divide(np.subtract(x, low[0], out=shifted), bin_width, out=xbin,
                        casting="unsafe")
        xbin += pad
        key += xbin
        order = np.argsort(key)
        packed = s.get("packed", n, np.float64, 4)  # x, y, z, r rows: one gather per candidate
        for k, values in enumerate((x, y, z, radii)):
            packed[:, k] = values
        spheres = take(packed, order, out=s.get("spheres", n, np.float64, 4))
        rs = spheres[:, 3]
        keys = take(key, order, out=s.get("keys", n, np.int64))
        starts = self._table(keys, size)
        # the (row, bin) range each sphere reaches on either side: its radius plus the largest
        wide = s.get("wide", n, np.int64)
        reached = np.add(rs, reach, out=s.get("reached", n, np.float64))
        np.floor_divide(reached, bin_width, out=wide, casting="unsafe")
        wide += 2  # one bin for where in its bin a sphere is, one for rounding
        lo = np.subtract(keys, wide, out=s.get("lo", n, np.int64))
        hi = np.add(keys, wide, out=s.get("hi", n, np.int64))
        hi += 1
        ends = s.get("ends", n, np.int64)
        index = s.arange(n)
        first = s.get("first", 5 * n, np.int64).reshape(5, n)
        begin = s.get("start", 5 * n, np.int64).reshape(5, n)
        count = s.get("count", 5 * n, np.int64).reshape(5, n)
        first[:] = index
        np.add(index, 1, out=begin[0])
        np.subtract(take(starts, hi, out=ends), begin[0], out=count[0])
        for k, offset in enumerate((bins, (ny - 1) * bins, ny * bins, (ny + 1) * bins), 1):
            lo += offset
            hi += offset
            take(starts, lo, out=begin[k])
            np.subtract(take(starts, hi, out=ends), begin[k], out=count[k])
            lo -= offset
            hi -= offset
        np.maximum(count, 0, out=count)
        # a neighbour row only where the sphere's reach crosses into it
        within = take(within, order, out=s.get("within_sorted", n, np.float64, 2))
        margin = 1e-6 * cell  # rounding of the cell offsets
        up_y = within[:, 0] + reached >= cell - margin
        up_z = within[:, 1] + reached >= cell - margin
        down_y = within[:, 0] <= reached + margin
        for k, reaches in enumerate((up_y, up_z & down_y, up_z, up_z & up_y), 1):
            count[k] *= reaches
        return self._test(first.ravel(), begin.ravel(), count.ravel(), order, spheres)

    def _table(self, keys: np.ndarray, size: int) -> np.ndarray:
        """``starts[k]``: the first sorted position whose key is >= k, for k in [0, size]."""
        s = self._scratch
        n = len(keys)
        runs = np.flatnonzero(keys[1:] != keys[:-1]) + 1
        marks = s.get("marks", size + 1, np.int64)
        marks.fill(n)
        marks[keys[0]] = 0
        marks[keys[runs]] = runs
        starts = s.get("starts", size + 1, np.int64)
        np.minimum.accumulate(marks[::-1], out=starts[::-1])
        return starts

    def _test(
        self, first: np.ndarray, begin: np.ndarray, count: np.ndarray, order: np.ndarray,
        spheres: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Exact tests of the candidate ranges, chunk by chunk; pairs in the caller's indices.
        ``spheres``: rows x, y, z, r in sorted order."""
        s = self._scratch
        total = np.cumsum(count, out=s.get("total", len(count), np.int64))
        found_i, found_j = [], []
        lo = 0
        while lo < len(count):
            done = int(total[lo - 1]) if lo else 0
            hi = max(int(np.searchsorted(total, done + CHUNK, "right")), lo + 1)
            a, b = expand_ranges(first[lo:hi], begin[lo:hi], count[lo:hi], s)
            m = len(a)
            self.tests += m
            one = take(spheres, a, out=s.get("one", m, np.float64, 4))
            other = take(spheres, b, out=s.get("other", m, np.float64, 4))
            reach = np.add(one[:, 3], other[:, 3], out=s.get("reach", m, np.float64))
            np.multiply(reach, reach, out=reach)
            np.subtract(one, other, out=one)
            d2 = np.einsum("ij,ij->i", one[:, :3], one[:, :3], out=s.get("d2", m, np.float64))
            hit = np.flatnonzero(np.less_equal(d2, reach, out=s.get("hit", m, np.bool_)))
            self._count(len(hit), len(count) // 5)
            found_i.append(order[a[hit]])
            found_j.append(order[b[hit]])
            lo = hi
        if not found_i:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        return np.concatenate(found_i), np.concatenate(found_j)

    def _brute(
        self, large: np.ndarray, centres: np.ndarray, radii: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Each large sphere against every sphere (large pairs once), in blocks."""
        n = len(radii)
        c = centres.astype(np.float64)
        is_large = np.zeros(n, bool)
        is_large[large] = True
        found_i, found_j = [], []
        block = max(1, CHUNK // n)
        for lo in range(0, len(large), block):
            rows = large[lo : lo + block]
            d = c[None, :, :] - c[rows, None, :]
            d2 = np.einsum("ijk,ijk->ij", d, d)
            reach = radii[rows, None] + radii[None, :]
            hit = d2 <= reach * reach
            # a large-large pair once (from its lower index), no sphere with itself
            hit &= ~is_large[None, :] | (np.arange(n)[None, :] > rows[:, None])
            self.tests += hit.size
            r, j = np.nonzero(hit)
            self._count(len(r), n)
            found_i.append(rows[r])
            found_j.append(j)
        return np.concatenate(found_i), np.concatenate(found_j)


    def _count(self, found: int, spheres: int) -> None:
        self._found += found
        if self._found > self.max_pairs:
            raise PairLimitError(
                f"collision: more than {self.max_pairs} overlapping pairs among {spheres} "
                f"spheres, the most one frame may find (Broadphase.max_pairs); are many "
                f"colliders at one place?")


def _pad(cell: float, bin_width: float) -> int:
    """Empty bins bordering each row, so that a range never runs into the neighbour row."""
    return int(2 * cell / bin_width) + 3
