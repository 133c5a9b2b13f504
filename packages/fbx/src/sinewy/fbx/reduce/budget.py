"""Splitting the error bound between the tracks.

A vertex of node ``j`` moves by at most the sum, over the tracks of ``j`` and of its ancestors,
of each track's value error times its sensitivity (``measure.sensitivities``). A track with a
budget ``eps`` (m) may therefore err by ``eps / sensitivity`` in its values, and the bound holds
wherever the budgets along every root-to-node path sum to at most the bound.

``allocate`` splits the bound so as to spend the fewest bits, a track's bits growing by about
``log2(1 / eps)`` per value: a node whose own tracks weigh ``w`` in a subtree weighing ``c``
takes ``w / c`` of what its ancestors left (the optimum of that cost on a tree). ``refine`` then
scales the budgets by the slack the exact measure finds in each subtree, since errors of
different tracks seldom line up at one vertex in one frame.
"""

from __future__ import annotations

import numpy as np

#: How far one refinement step moves towards the measured slack (1: all the way).
_GAIN = 0.7
#: The most one refinement step may scale a budget by, up or down.
_STEP = 4.0


def subtree_totals(values: np.ndarray, parents: np.ndarray, reduce: np.ufunc) -> np.ndarray:
    """Per node, ``reduce`` (``np.add``, ``np.maximum``) of ``values`` over its subtree."""
    out = np.array(values, dtype=np.float64)
    for i in range(len(parents) - 1, 0, -1):  # children after parents: leaves first
        p = parents[i]
        if p >= 0:
            out[p] = reduce(out[p], out[i])
    return out


def allocate(parents: np.ndarray, weights: np.ndarray, bound: float,
             reserved: np.ndarray) -> np.ndarray:
    """Budgets (m, ``(N, 3)``) for tracks of ``weights`` ``(N, 3)`` (0: no budget); each node
    first sets aside ``reserved[i]`` (the known error of its dropped tracks) on its paths."""
    own = weights.sum(axis=1)
    subtree = subtree_totals(own, parents, np.add)
    left = np.empty(len(parents))  # budget left for a node and its subtree
    node_budget = np.zeros(len(parents))
    for i, p in enumerate(parents):
        left[i] = (bound if p < 0 else left[p] - node_budget[p]) - reserved[i]
        if subtree[i] > 0:
            node_budget[i] = max(left[i], 0.0) * own[i] / subtree[i]
    share = np.divide(weights, own[:, None], out=np.zeros_like(weights, dtype=np.float64),
                      where=own[:, None] > 0)
    return node_budget[:, None] * share


def refine(scale: np.ndarray, node_errors: np.ndarray, parents: np.ndarray,
           bound: float) -> np.ndarray:
    """The budget scale ``(N, 3)`` moved by the slack of each node's subtree: the bound over
    the largest measured error below the node (``node_errors`` (N,), m)."""
    worst = subtree_totals(node_errors, parents, np.maximum)
    slack = bound / np.maximum(worst, bound * 1e-3)
    return scale * np.clip(slack, 1 / _STEP, _STEP)[:, None] ** _GAIN
