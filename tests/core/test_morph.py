"""``sinewy.core.morph``: effective shape weights (in-betweens, negative full weights, weights
past the outer shapes) against a separate hat-function formulation, the blended positions and
normals against a dense per-shape sum, ``out=`` and weight-track sampling."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from sinewy.core.assets import Clip, MorphTargets
from sinewy.core.assets.layout import TRACK_RECORD
from sinewy.core.morph import apply_morphs, sample_weights, shape_weights


def random_targets(rng: np.random.Generator, vertices: int = 50, channels: int = 6
                   ) -> MorphTargets:
    """Channels of 1..4 shapes at distinct non-zero full weights in -2..2 (sorted), each shape
    moving a random subset of the vertices."""
    channel_shapes, weights, ranges, picks = [], [], [], []
    total = 0
    for _ in range(channels):
        count = int(rng.integers(1, 5))
        full = np.sort(rng.choice([w for w in np.round(np.linspace(-2, 2, 41), 2) if w], count,
                                  replace=False))
        channel_shapes.append((len(weights), count))
        for w in full:
            moved = np.sort(rng.choice(vertices, int(rng.integers(1, vertices)), replace=False))
            weights.append(w)
            ranges.append((total, len(moved)))
            picks.append(moved)
            total += len(moved)
    return MorphTargets([f"c{i}" for i in range(channels)], np.array(channel_shapes),
                        np.zeros(channels, np.float32), [f"s{i}" for i in range(len(weights))],
                        np.array(weights, np.float32), np.array(ranges),
                        np.concatenate(picks).astype(np.uint32),
                        rng.normal(size=(total, 3)).astype(np.float32),
                        rng.normal(size=(total, 3)).astype(np.float32) * 0.1)


def hat_weights(full: list[float], x: float) -> list[float]:
    """Each shape's weight: the piecewise-linear function through the points (0 and the full
    weights) that is 1 at the shape's own point and 0 at the others, its outer pieces extended
    (one shape and the base at a time, by the two-point line formula)."""
    points = sorted([0.0, *full])
    if x <= points[1]:
        a, b = points[0], points[1]
    elif x >= points[-2]:
        a, b = points[-2], points[-1]
    else:
        a, b = next((p, q) for p, q in itertools.pairwise(points) if p <= x <= q)
    out = []
    for w in full:
        if w == a:
            out.append((b - x) / (b - a))
        elif w == b:
            out.append((x - a) / (b - a))
        else:
            out.append(0.0)
    return out


def test_effective_weights_match_hat_functions() -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        targets = random_targets(rng)
        x = rng.uniform(-3, 3, targets.channel_count)
        x[0] = float(targets.shape_weights[0])  # exactly at a point
        got = shape_weights(targets, x)
        for c, (first, count) in enumerate(targets.channel_shapes.tolist()):
            full = targets.shape_weights[first:first + count].astype(np.float64).tolist()
            np.testing.assert_allclose(got[first:first + count], hat_weights(full, x[c]),
                                       atol=1e-5, err_msg=(full, x[c]))


@pytest.mark.parametrize(("full", "x", "expected"), [
    ([1.0], 0.5, [0.5]), ([1.0], 2.0, [2.0]), ([1.0], -1.0, [-1.0]),
    ([0.5, 1.0], -1.0, [-2.0, 0.0]),  # below the base: the first segment extended (ufbx, Maya)
    ([0.5, 1.0], 0.75, [0.5, 0.5]), ([0.5, 1.0], 1.5, [-1.0, 2.0]),
    ([-0.499, -0.249, 1.0], 2.0, [0.0, 0.0, 2.0]),
    ([-0.499, -0.249, 1.0], -1.0, [3.004, -2.004, 0.0]),  # past the most negative shape
])
def test_the_worked_cases_of_the_docs(full: list[float], x: float, expected: list[float]) -> None:
    """As the shared blend case's channels at their rest and end weights (ufbx's
    ``effective_weight``: LiftTop -1 -> -2 on its 0.5 shape)."""
    count = len(full)
    targets = MorphTargets(["c"], np.array([[0, count]]), np.zeros(1, np.float32),
                           ["s"] * count, np.array(full, np.float32),
                           np.zeros((count, 2), np.int64), np.zeros(0, np.uint32),
                           np.zeros((0, 3), np.float32), np.zeros((0, 3), np.float32))
    np.testing.assert_allclose(shape_weights(targets, np.array([x])), expected, atol=1e-4)


def test_apply_morphs_is_the_dense_sum_and_writes_into_out() -> None:
    rng = np.random.default_rng(1)
    targets = random_targets(rng, vertices=40)
    positions = rng.normal(size=(40, 3)).astype(np.float32)
    normals = rng.normal(size=(40, 3)).astype(np.float32)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    x = rng.uniform(-2.5, 2.5, targets.channel_count)
    effective = np.concatenate([hat_weights(targets.shape_weights[a:a + n].tolist(), x[c])
                                for c, (a, n) in enumerate(targets.channel_shapes.tolist())])
    dense_p, dense_n = positions.astype(np.float64), normals.astype(np.float64)
    moved = np.zeros(40, bool)
    for s, (a, n) in enumerate(targets.shape_ranges.tolist()):
        for k in range(a, a + n):
            v = int(targets.vertices[k])
            dense_p[v] += effective[s] * targets.position_deltas[k]
            dense_n[v] += effective[s] * targets.normal_deltas[k]
            moved[v] = True
    dense_n[moved] /= np.linalg.norm(dense_n[moved], axis=1, keepdims=True)
    out = (np.empty_like(positions), np.empty_like(normals))
    got_p, got_n = apply_morphs(positions, normals, targets, x, out=out)
    assert got_p is out[0] and got_n is out[1]
    np.testing.assert_allclose(got_p, dense_p, atol=2e-5)
    np.testing.assert_allclose(got_n, dense_n, atol=2e-5)
    unmoved, _ = apply_morphs(positions, None, targets, np.zeros(targets.channel_count))
    np.testing.assert_array_equal(unmoved, positions)


def test_weight_tracks_interpolate_and_hold() -> None:
    clip = Clip("c", 1.0, 10.0, 10.0, 0.0, 11, np.zeros(0, TRACK_RECORD), np.zeros(0, np.uint8),
                np.zeros(0, np.uint8),
                weight_channel=np.array([2, 0], np.uint32),
                weight_key_offset=np.array([0, 3, 4], np.uint32),
                weight_key_frames=np.array([2, 4, 8, 0], np.uint16),
                weight_values=np.float32([1.0, -1.0, 0.5, 0.25]))
    rest = np.float32([9.0, 9.0, 9.0])
    for time, expected in [(0.0, 1.0), (0.2, 1.0), (0.3, 0.0), (0.6, -0.25), (0.8, 0.5),
                           (1.0, 0.5)]:
        weights = sample_weights(clip, time, rest.copy())
        assert weights[2] == pytest.approx(expected), time
        assert weights[0] == 0.25 and weights[1] == 9.0  # one key; untracked holds its rest
