"""A bounding-volume hierarchy over triangles, built by binned SAH: the one kernel of the
converter (which stores it in the ``.snw``) and of the runtime (a mesh collider made from
arrays builds it once), so both give the same tree.

The tree is an array of ``NODE`` records in breadth-first order. A node holds the box of its
triangles; an inner node (``count == 0``) has its children at ``first`` and ``first + 1``; a
leaf holds the triangles ``first : first + count`` of the mesh's triangle list, which the build
reorders (``order``) so that every leaf's triangles are contiguous. Node 0 is the root.

The build goes level by level, every node of a level at once: triangle centroids are put in
``BINS`` bins along the longest axis of their node's centroid box, the surface-area cost of the
``BINS - 1`` planes between bins comes from prefix and suffix boxes, and a node splits at the
cheapest plane unless a leaf costs less (or it holds ``LEAF`` triangles or fewer).
"""

from __future__ import annotations

import numpy as np

NODE = np.dtype([("low", "<f4", (3,)), ("high", "<f4", (3,)), ("first", "<u4"),
                 ("count", "<u4")])
BINS = 16
LEAF = 4  # triangles a node holds before it is worth splitting
MAX_LEAF = 16  # triangles whose centroids coincide are halved down to this
TRAVERSAL = 1.0  # the cost of visiting a node, in units of one triangle test
MAX_DEPTH = 64


def triangle_boxes(positions: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, ...]:
    """The (low, high) float32 box of each triangle ``(T, 3)`` of ``positions``."""
    corners = positions[triangles]  # (T, 3 corners, 3)
    return corners.min(axis=1), corners.max(axis=1)


def _area(low: np.ndarray, high: np.ndarray) -> np.ndarray:
    size = np.maximum(high - low, 0)
    return 2 * (size[..., 0] * size[..., 1] + size[..., 1] * size[..., 2]
                + size[..., 2] * size[..., 0])


def build_bvh(positions: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The tree over ``triangles`` ``(T, 3)`` (vertex indices into ``positions`` ``(V, 3)``):
    ``(nodes, order)``, where leaf ranges index ``triangles[order]``. Empty meshes have one
    empty leaf."""
    positions = np.asarray(positions, np.float32)
    triangles = np.asarray(triangles, np.int64).reshape(-1, 3)
    n = len(triangles)
    if not n:
        node = np.zeros(1, NODE)
        return node, np.zeros(0, np.int64)
    low, high = triangle_boxes(positions, triangles)
    centroid = (low.astype(np.float64) + high) / 2
    order = np.arange(n, dtype=np.int64)
    nodes = np.zeros(2 * n, NODE)  # a binary tree over n leaves has at most 2n - 1 nodes
    # the nodes of the level being split: their first triangle (into order), count, index
    starts, counts, ids = np.zeros(1, np.int64), np.array([n], np.int64), np.zeros(1, np.int64)
    levels = []  # the inner nodes of each level, for the boxes
    made = 1
    for depth in range(MAX_DEPTH + 1):
        local = np.cumsum(counts) - counts  # each node's first row among the level's rows
        segment = np.repeat(np.arange(len(starts)), counts)
        rows = np.repeat(starts - local, counts) + np.arange(len(segment))  # into order
        level_order = order[rows]
        c = centroid[level_order]
        c_low = np.minimum.reduceat(c, local)
        extent = np.maximum.reduceat(c, local) - c_low
        axis = np.argmax(extent, axis=1)
        span = extent[np.arange(len(starts)), axis]
        t_bin = _bins(c, c_low, axis, span, segment)
        split = _binned_split(segment, t_bin, low[level_order], high[level_order], counts,
                              span)
        inner = (counts > LEAF) & (depth < MAX_DEPTH) & ((split >= 0) | (counts > MAX_LEAF))
        child = made + 2 * (np.cumsum(inner) - 1)
        made += 2 * int(inner.sum())
        nodes["first"][ids] = np.where(inner, child, starts)
        nodes["count"][ids] = np.where(inner, 0, counts)
        if not inner.any():
            break
        levels.append((ids[inner], child[inner]))
        # each inner node's triangles: its left bins first (in their order), or two halves
        go_right = np.where(split[segment] >= 0, t_bin > split[segment],
                            np.arange(len(segment)) - local[segment] >= counts[segment] // 2)
        order[rows] = level_order[np.lexsort((go_right, segment))]
        left = np.bincount(segment, weights=~go_right, minlength=len(starts)).astype(np.int64)
        kept = np.flatnonzero(inner)
        starts = np.stack([starts[kept], starts[kept] + left[kept]], 1).reshape(-1)
        counts = np.stack([left[kept], counts[kept] - left[kept]], 1).reshape(-1)
        ids = np.stack([child[kept], child[kept] + 1], 1).reshape(-1)
    nodes = nodes[:made]
    _fill_boxes(nodes, levels, low[order], high[order])
    return nodes, order


def _bins(c: np.ndarray, c_low: np.ndarray, axis: np.ndarray, span: np.ndarray,
          segment: np.ndarray) -> np.ndarray:
    """The bin (0..BINS-1) of each centroid along its node's axis."""
    rows = np.arange(len(c))
    along = c[rows, axis[segment]] - c_low[segment, axis[segment]]
    scale = np.where(span > 0, BINS / np.where(span > 0, span, 1), 0)[segment]
    return np.minimum((along * scale).astype(np.int64), BINS - 1)


def _binned_split(segment: np.ndarray, t_bin: np.ndarray, low: np.ndarray, high: np.ndarray,
                  counts: np.ndarray, span: np.ndarray) -> np.ndarray:
    """Per node, the last bin of the cheapest plane's left side, or -1 where no plane beats a
    leaf (or the centroids coincide)."""
    nodes = len(counts)
    key = segment * BINS + t_bin
    bin_count = np.bincount(key, minlength=nodes * BINS).reshape(nodes, BINS)
    sort = np.argsort(key, kind="stable")
    sorted_key = key[sort]
    heads = np.flatnonzero(np.r_[True, sorted_key[1:] != sorted_key[:-1]])
    b_low = np.full((nodes * BINS, 3), np.inf, np.float32)
    b_high = np.full((nodes * BINS, 3), -np.inf, np.float32)
    b_low[sorted_key[heads]] = np.minimum.reduceat(low[sort], heads)
    b_high[sorted_key[heads]] = np.maximum.reduceat(high[sort], heads)
    b_low, b_high = b_low.reshape(nodes, BINS, 3), b_high.reshape(nodes, BINS, 3)
    left_area = _area(np.minimum.accumulate(b_low, 1), np.maximum.accumulate(b_high, 1))
    right_area = _area(np.minimum.accumulate(b_low[:, ::-1], 1),
                       np.maximum.accumulate(b_high[:, ::-1], 1))[:, ::-1]
    left_n = np.cumsum(bin_count, 1)
    right_n = counts[:, None] - left_n + bin_count
    both = (left_n[:, :-1] > 0) & (right_n[:, 1:] > 0)
    cost = np.where(both, np.nan_to_num(left_area[:, :-1]) * left_n[:, :-1]
                    + np.nan_to_num(right_area[:, 1:]) * right_n[:, 1:], np.inf)
    best = np.argmin(cost, axis=1)
    best_cost = cost[np.arange(nodes), best]
    node_area = _area(b_low.min(1), b_high.max(1))
    worth = best_cost + TRAVERSAL * node_area < counts * node_area
    return np.where(np.isfinite(best_cost) & (worth | (counts > MAX_LEAF)) & (span > 0),
                    best, -1)


def refit_bvh(nodes: np.ndarray, positions: np.ndarray, triangles: np.ndarray) -> None:
    """Refit the boxes of ``nodes`` (a tree ``build_bvh`` made) in place to moved
    ``positions``: the same triangles ``(T, 3)``, in the tree's order. The tree's shape is
    kept, so queries stay exact; it only gets looser as parts move apart (for platforms, doors,
    anything that moves by a bounded amount)."""
    triangles = np.asarray(triangles, np.int64).reshape(-1, 3)
    if not len(triangles):
        return
    levels, level = [], np.zeros(1, np.int64)
    while len(level):
        parents = level[nodes["count"][level] == 0]
        children = nodes["first"][parents].astype(np.int64)
        levels.append((parents, children))
        level = np.concatenate([children, children + 1])
    low, high = triangle_boxes(np.asarray(positions, np.float32), triangles)
    _fill_boxes(nodes, levels, low, high)


def _fill_boxes(nodes: np.ndarray, levels: list[tuple[np.ndarray, np.ndarray]],
                low: np.ndarray, high: np.ndarray) -> None:
    """Every node's box: each leaf's from its triangles, then each inner node's from its
    children's, the deepest level first."""
    leaves = np.flatnonzero(nodes["count"] > 0)
    leaves = leaves[np.argsort(nodes["first"][leaves])]  # the leaves tile the triangles
    box_low = np.empty((len(nodes), 3), np.float32)
    box_high = np.empty((len(nodes), 3), np.float32)
    first = nodes["first"][leaves].astype(np.int64)
    box_low[leaves] = np.minimum.reduceat(low, first)
    box_high[leaves] = np.maximum.reduceat(high, first)
    for parents, children in reversed(levels):
        box_low[parents] = np.minimum(box_low[children], box_low[children + 1])
        box_high[parents] = np.maximum(box_high[children], box_high[children + 1])
    nodes["low"], nodes["high"] = box_low, box_high
