"""The reducer's parts against plain reference code: key selection, the budget split, the
sensitivities (against displacements measured by ``tests/clip_error.py``) and the grid step."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from clip_error import matrices, model, vertices
from sinewy.core.assets import ROTATION, TRANSLATION
from sinewy.offline.reduce import budget, fit, keys
from sinewy.offline.reduce.measure import Reference, sensitivities
from test_reduce import tree


def _slerp(a: np.ndarray, b: np.ndarray, t: float) -> np.ndarray:
    a, b = a.astype(np.float64), b.astype(np.float64)
    if np.dot(a, b) < 0:
        b = -b
    angle = np.arccos(min(1.0, np.dot(a, b)))
    if angle < 1e-7:
        return a + t * (b - a)
    return (np.sin((1 - t) * angle) * a + np.sin(t * angle) * b) / np.sin(angle)


def _gap(got: np.ndarray, want: np.ndarray, rotation: bool) -> float:
    gap = np.linalg.norm(got - want)
    return min(gap, np.linalg.norm(got + want)) if rotation else gap


@pytest.mark.parametrize("rotation", [False, True])
def test_kept_keys_interpolate_within_tolerance(rotation: bool) -> None:
    rng = np.random.default_rng(7)
    frames = 300
    t = np.arange(frames) / 30.0
    if rotation:
        angle = np.sin(t / 3)[:, None] * [0.5, 0.2, 0.1] + 1e-4 * rng.normal(size=(frames, 3))
        raw = np.c_[np.sin(angle / 2), np.cos(angle.sum(axis=1) / 2)]
        raw /= np.linalg.norm(raw, axis=1, keepdims=True)
    else:
        raw = np.c_[np.sin(t / 3), (t / 10) ** 2, np.where(t > 5, 1.0, 0.0)]
    tolerance = np.full(frames, 1e-3) * (1 + (np.arange(frames) % 7 == 0))
    stored = raw.astype(np.float32)
    reach = keys.reaches(stored, raw, tolerance, rotation)
    kept = keys.select(stored, raw, tolerance, rotation)
    assert kept[0] == 0 and kept[-1] == frames - 1 and (np.diff(kept) > 0).all()
    assert len(kept) < frames / 2  # smooth enough for most frames to go
    for a, b in itertools.pairwise(kept):
        for f in range(a + 1, b):
            w = (f - a) / (b - a)
            got = _slerp(stored[a], stored[b], w) if rotation else \
                stored[a] + w * (stored[b] - stored[a])
            assert _gap(got, raw[f], rotation) <= tolerance[f] * (1 + 1e-5)
    # each reach is the longest of SPANS whose spans, and all shorter ones, keep the tolerance
    for a in rng.choice(frames - 1, 25, replace=False):
        expected = 1
        for span in keys.SPANS:
            if a + span >= frames or any(
                    _gap(_slerp(stored[a], stored[a + span], m / span) if rotation else
                         stored[a] + m / span * (stored[a + span] - stored[a]),
                         raw[a + m], rotation) > tolerance[a + m] * (1 + 1e-5)
                    for m in range(1, span)):
                break
            expected = span
        assert reach[a] == expected, a


def test_budgets_along_every_path_sum_to_at_most_the_bound() -> None:
    rng = np.random.default_rng(2)
    parents = np.array([-1, 0, 0, 1, 1, 1, 2, 6, 7, 7, -1, 10], np.int32)
    weights = rng.integers(0, 2, (12, 3)).astype(float)
    weights[0] = 1
    reserved = rng.uniform(0, 1e-6, 12)
    eps = budget.allocate(parents, weights, 1e-4, reserved)
    assert (eps[weights == 0] == 0).all() and (eps[weights > 0] > 0).all()
    for leaf in range(12):
        total, node = 0.0, leaf
        while node >= 0:
            total += eps[node].sum() + reserved[node]
            node = parents[node]
        assert total <= 1e-4 * (1 + 1e-12)
    chain = np.arange(-1, 4, dtype=np.int32)  # five equal tracks in a chain: equal shares
    np.testing.assert_allclose(budget.allocate(chain, np.tile([1.0, 0, 0], (5, 1)), 1e-4,
                                               np.zeros(5))[:, 0], 2e-5)


def test_refinement_follows_the_slack_of_each_subtree() -> None:
    parents = np.array([-1, 0, 0, 2], np.int32)
    errors = np.array([0.2, 0.5, 1.5, 0.2]) * 1e-4
    ones = np.ones((4, 3))
    scaled = budget.refine([(ones, errors)], parents, 1e-4)
    assert scaled[1, 0] > 1 > scaled[0, 0]  # node 0 sees its worst subtree error, 1.5x the bound
    assert scaled[2, 0] == scaled[0, 0] < 1 < scaled[3, 0]
    # a second round: errors that grew with the square of the scale move it by its square root
    again = budget.refine([(ones, errors), (ones * 2, errors * 4)], parents, 1e-4)
    expected = 2 * np.sqrt(0.97e-4 / subtree_worst(errors * 4, parents))
    np.testing.assert_allclose(again[:, 0], np.clip(expected, 2 / 4, 2 * 4))


def subtree_worst(errors: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """Per node, the largest error in its subtree (by hand)."""
    out = errors.copy()
    for node in range(len(parents)):
        parent = parents[node]
        while parent >= 0:
            out[parent] = max(out[parent], errors[node])
            parent = parents[parent]
    return out


def test_sensitivities_bound_the_displacement_they_promise() -> None:
    """A small random change of one track's value at one frame moves no virtual vertex (model
    space, by the independent code) farther than the sensitivity times the change."""
    nodes, raw = tree(9, 12, seed=4)
    raw.scale[:, 3] = [1.5, 0.5, 2.0]  # a non-uniform scale inside the hierarchy
    channels = (raw.translation, raw.rotation, raw.scale)
    gain = sensitivities(Reference(channels, nodes, 0.03))
    rest = (nodes.translation, nodes.rotation, nodes.scale)
    local = vertices(nodes.parents, rest)
    rng = np.random.default_rng(5)
    frame = 6
    before = np.einsum("nij,naj->nai", model(nodes.parents, matrices(
        *(c[frame] for c in channels))), local)
    for _ in range(120):
        node, channel = int(rng.integers(0, 9)), int(rng.integers(0, 3))
        moved = [np.array(c[frame], np.float64) for c in channels]
        step = rng.normal(size=moved[channel].shape[1]) * 1e-4
        if channel == ROTATION:
            q = moved[1][node] + step
            step = q / np.linalg.norm(q) - moved[1][node]
        moved[channel][node] += step
        after = np.einsum("nij,naj->nai", model(nodes.parents, matrices(*moved)), local)
        shift = np.linalg.norm(after - before, axis=-1).max()
        assert shift <= gain[channel, frame, node] * np.linalg.norm(step) * (1 + 1e-3)


def test_a_track_held_at_zero_gets_a_step_code() -> None:
    # Every step code passes for exact zeros: the search stops at the coarsest code, 0 (it
    # went on to -1, which no record can store: a glTF node held at translation 0).
    values = np.zeros((3, 2, 3))
    step, good = fit.coarsest_steps(values, np.full((3, 2), 1e-4), TRANSLATION,
                                    np.zeros(2, np.int64))
    assert good.all() and (step == 0).all()


def test_the_grid_step_found_keeps_the_tolerance_and_is_near_the_coarsest() -> None:
    rng = np.random.default_rng(9)
    values = np.cumsum(rng.normal(size=(50, 6, 3)) * 0.01, axis=0)
    tolerance = rng.uniform(1e-5, 2e-5, (50, 6))  # frames differ as their levers do
    layout = np.zeros(6, np.int64)
    step, good = fit.coarsest_steps(values, tolerance, TRANSLATION, layout)
    assert good.all()

    def passing(codes: np.ndarray) -> np.ndarray:  # per track, at step codes ``codes``
        delta = 2.0 ** (-codes / 8.0)
        decoded = np.rint(values / delta[:, None]) * delta[:, None]
        return (np.linalg.norm(decoded - values, axis=-1) <= tolerance).all(axis=0)

    assert passing(step).all()
    edge = [max(e for e in range(256) if not passing(np.full(6, e))[i]) for i in range(6)]
    assert (step - edge <= 1 + 4).all()  # within half an octave of the finest failing step
