"""The sphere hierarchy: colliders nested as their entities' Transforms are, and its pair search.

A collider's parent is the collider of its nearest ancestor Transform that has one. Each node has
its own sphere and a subtree sphere that encloses its own and its children's subtree spheres,
recomputed bottom-up, one vectorised step per depth level, from the frame's world spheres.

Pairs: the roots' subtree spheres go through the broadphase in one pass; children of one parent
are tested pairwise (the sibling pairs are listed when the hierarchy changes). Where two subtree
spheres overlap the search goes down a level, level by level for all pairs at once; where they
do not, nothing below them is tested. A collider is never tested against its own ancestors or
descendants (they move together). Layers and masks prune too: a subtree's layer and mask are
the union of its members'.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sinewy.collision._arrays import expand_ranges, take
from sinewy.collision.broadphase import Broadphase


@dataclass
class Spheres:
    """Spheres of the hierarchy's nodes in node order: centres (N, 3), radii (N,), and the
    layer and mask bits of each."""

    centres: np.ndarray
    radii: np.ndarray
    layer: np.ndarray
    mask: np.ndarray


class Hierarchy:
    """The collider tree over ``parents`` (per table row: the parent's row, -1 for a root).

    ``rows`` maps node index (depth order, children of a node contiguous) to table row.
    """

    def __init__(self, parents: np.ndarray) -> None:
        parents = np.asarray(parents, np.int64)
        n = len(parents)
        node_of = np.full(n, -1, np.int64)
        rows_by_level = [np.flatnonzero(parents < 0)]
        node_of[rows_by_level[0]] = np.arange(len(rows_by_level[0]))
        placed = len(rows_by_level[0])
        while placed < n:
            children = np.flatnonzero((parents >= 0) & (node_of[np.maximum(parents, 0)] >= 0)
                                      & (node_of < 0))
            if not len(children):
                raise ValueError("collider hierarchy: a parent row that is not in the tree")
            children = children[np.argsort(node_of[parents[children]], kind="stable")]
            node_of[children] = np.arange(placed, placed + len(children))
            rows_by_level.append(children)
            placed += len(children)
        self.rows = np.concatenate(rows_by_level)
        self.parent = np.where(parents[self.rows] >= 0, node_of[np.maximum(parents, 0)][self.rows],
                               -1)
        bounds = np.cumsum([0] + [len(level) for level in rows_by_level])
        self.levels = np.stack([bounds[:-1], bounds[1:]], axis=1)
        self.roots = int(self.levels[0, 1])
        self.child_count = np.bincount(self.parent[self.roots :], minlength=n).astype(np.int64)
        self.child_start = np.full(n, n, np.int64)
        has = np.flatnonzero(self.child_count)
        self.child_start[has] = np.searchsorted(self.parent[self.roots :], has) + self.roots
        self.siblings = self._sibling_pairs()
        self.tests = 0

    @property
    def flat(self) -> bool:
        """No collider has a parent."""
        return self.roots == len(self.rows)

    def _sibling_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        first, second = [], []
        for node in np.flatnonzero(self.child_count > 1):
            start, count = self.child_start[node], self.child_count[node]
            i, j = np.triu_indices(int(count), 1)
            first.append(i + start)
            second.append(j + start)
        if not first:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        return np.concatenate(first), np.concatenate(second)

    def subtree(self, own: Spheres) -> Spheres:
        """Each node's subtree sphere (enclosing its own and its descendants'), bottom-up."""
        centres, radii = own.centres.astype(np.float64), own.radii.astype(np.float64)
        layer, mask = own.layer.copy(), own.mask.copy()
        for start, end in self.levels[:0:-1]:
            parent = self.parent[start:end]
            segment = np.flatnonzero(np.r_[True, parent[1:] != parent[:-1]])
            up = parent[segment]
            c, r = centres[start:end], radii[start:end]
            low = np.minimum(np.minimum.reduceat(c - r[:, None], segment),
                             centres[up] - radii[up, None])
            high = np.maximum(np.maximum.reduceat(c + r[:, None], segment),
                              centres[up] + radii[up, None])
            middle = (low + high) / 2
            reach = np.linalg.norm(c - np.repeat(middle, np.diff(np.r_[segment, end - start]),
                                                 axis=0), axis=1) + r
            radii[up] = np.maximum(np.maximum.reduceat(reach, segment),
                                   np.linalg.norm(middle - centres[up], axis=1) + radii[up])
            centres[up] = middle
            layer[up] |= np.bitwise_or.reduceat(layer[start:end], segment)
            mask[up] |= np.bitwise_or.reduceat(mask[start:end], segment)
        return Spheres(centres, radii, layer, mask)

    def pairs(self, own: Spheres, broadphase: Broadphase) -> tuple[np.ndarray, np.ndarray]:
        """Node pairs ``(i, j)`` whose own spheres overlap and whose layers and masks match."""
        if self.flat:
            i, j = broadphase.pairs(own.centres, own.radii)
            self.tests = broadphase.tests
            keep = _masks_match(own, i, own, j)
            return i[keep], j[keep]
        sub = self.subtree(own)
        i, j = broadphase.pairs(sub.centres[: self.roots], sub.radii[: self.roots])
        si, sj = self.siblings
        self.tests = broadphase.tests + len(si)
        near = _overlap(sub, si, sub, sj)
        ta = np.concatenate([i, si[near]])
        tb = np.concatenate([j, sj[near]])
        keep = _masks_match(sub, ta, sub, tb)
        return self._descend(ta[keep], tb[keep], own, sub)

    def _descend(
        self, ta: np.ndarray, tb: np.ndarray, own: Spheres, sub: Spheres
    ) -> tuple[np.ndarray, np.ndarray]:
        """From subtree pairs known to overlap, down to the own spheres, a level per round.

        A subtree pair (a, b) stands for every member of a against every member of b: the pair
        (a, b) itself, a's own sphere against each child subtree of b, and each child subtree
        of a against b. An (own a, subtree y) pair stands for a against every member of y."""
        found_i, found_j = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)]
        oa = ob = np.zeros(0, np.int64)
        while len(ta) or len(oa):
            la, lb = np.concatenate([ta, oa]), np.concatenate([tb, ob])
            hit = _overlap(own, la, own, lb) & _masks_match(own, la, own, lb)
            self.tests += len(la)
            found_i.append(la[hit])
            found_j.append(lb[hit])
            na, nb = expand_ranges(la, self.child_start[lb], self.child_count[lb])
            keep = _overlap(own, na, sub, nb) & _masks_match(own, na, sub, nb)
            self.tests += len(na)
            oa, ob = na[keep], nb[keep]
            nb, na = expand_ranges(tb, self.child_start[ta], self.child_count[ta])
            keep = _overlap(sub, na, sub, nb) & _masks_match(sub, na, sub, nb)
            self.tests += len(na)
            ta, tb = na[keep], nb[keep]
        return np.concatenate(found_i), np.concatenate(found_j)


def _overlap(s: Spheres, i: np.ndarray, t: Spheres, j: np.ndarray) -> np.ndarray:
    d = take(s.centres, i).astype(np.float64) - take(t.centres, j)
    reach = s.radii[i].astype(np.float64) + t.radii[j]
    return np.einsum("ij,ij->i", d, d) <= reach * reach


def _masks_match(s: Spheres, i: np.ndarray, t: Spheres, j: np.ndarray) -> np.ndarray:
    return ((s.layer[i] & t.mask[j]) != 0) & ((t.layer[j] & s.mask[i]) != 0)
