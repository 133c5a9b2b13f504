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

#: How far the first refinement step moves towards the measured slack (1: all the way).
_GAIN = 0.7
#: The most one refinement step may scale a budget by, up or down.
_STEP = 4.0
#: The share of the bound a refinement aims the largest error at.
_AIM = 0.97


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


def refine(history: list[tuple[np.ndarray, np.ndarray]], parents: np.ndarray,
           bound: float) -> np.ndarray:
    """The next budget scale ``(N, 3)`` from the rounds so far (``history``: each round's scale
    and measured per-node error, m): each node's scale moves so that the largest error below it
    would reach ``_AIM`` of the bound, along the power law the last two rounds show (their
    error over scale, in logs), or ``_GAIN`` the first time."""
    scale, errors = history[-1]
    worst = subtree_totals(errors, parents, np.maximum)
    exponent = np.full(len(parents), _GAIN)
    if len(history) > 1:
        before = subtree_totals(history[-2][1], parents, np.maximum)
        moved = np.log(scale[:, 0] / history[-2][0][:, 0])
        grew = np.log(np.maximum(worst, 1e-12) / np.maximum(before, 1e-12))
        steep = np.abs(moved) > 0.05
        exponent[steep] = 1.0 / np.clip(grew[steep] / moved[steep], 0.5, 2.0)
    factor = (_AIM * bound / np.maximum(worst, bound * 1e-3)) ** exponent
    return scale * np.clip(factor, 1 / _STEP, _STEP)[:, None]
