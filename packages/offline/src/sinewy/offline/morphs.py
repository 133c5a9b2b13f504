"""Blend channel weight tracks for the clips: a track per channel whose weight moves in the
clip, with the keys that keep every sampled weight within the error bound (as vertex motion).
"""

from __future__ import annotations

import itertools

import numpy as np
from sinewy.core.assets import Mesh, MorphTargets


def weight_tolerances(meshes: list[Mesh], max_error_mm: float) -> np.ndarray:
    """Per blend channel of ``meshes`` (the asset's numbering), the weight error that moves no
    vertex by more than ``max_error_mm`` (mesh geometry space) even when every channel of its
    mesh errs at once: ``max_error / max over vertices of sum over channels of slope``, where a
    channel's slope at a vertex is the steepest segment (delta change per unit of weight) of
    the piecewise-linear path through 0 and its shapes at their full weights."""
    tolerances = []
    for mesh in meshes:
        targets = mesh.morph_targets
        if targets is None:
            continue
        slopes = sum(_vertex_slopes(targets, first, count, len(mesh.positions))
                     for first, count in targets.channel_shapes.tolist())
        steepest = float(np.max(slopes, initial=0.0))
        tolerance = max_error_mm / 1000.0 / steepest if steepest > 0 else np.inf
        tolerances += [tolerance] * targets.channel_count
    return np.array(tolerances, np.float64)


def _vertex_slopes(targets: MorphTargets, first: int, count: int, vertices: int) -> np.ndarray:
    """Per vertex, the most it moves (m) per unit of one channel's weight."""
    weights = [0.0]
    deltas = [np.zeros((vertices, 3))]
    for shape in range(first, first + count):
        start, size = targets.shape_ranges[shape].tolist()
        dense = np.zeros((vertices, 3))
        dense[targets.vertices[start:start + size]] = targets.position_deltas[start:start + size]
        weights.append(float(targets.shape_weights[shape]))
        deltas.append(dense)
    order = np.argsort(weights, kind="stable")
    steepest = np.zeros(vertices)
    for a, b in itertools.pairwise(order):
        step = np.linalg.norm(deltas[b] - deltas[a], axis=1) / (weights[b] - weights[a])
        steepest = np.maximum(steepest, step)
    return steepest


def weight_tracks(weights: np.ndarray, rest: np.ndarray, tolerances: np.ndarray
                  ) -> dict[str, np.ndarray]:
    """``Clip`` weight track fields for per-frame weights ``(F, C)``: no track for a channel
    that stays at its rest weight, one key for a constant one, else the keys of a
    Douglas-Peucker pass (first and last frame kept) within the channel's tolerance of every
    sample (0: every frame where the weight does not lie on a line through its neighbours)."""
    channels, offsets, frames, values = [], [0], [], []
    for channel in range(weights.shape[1]):
        track = weights[:, channel].astype(np.float64)
        if np.all(track == rest[channel]):
            continue
        if np.all(track == track[0]):
            keys = np.zeros(1, np.int64)
        else:
            keys = _simplify(track, tolerances[channel])
        channels.append(channel)
        frames.append(keys)
        values.append(track[keys])
        offsets.append(offsets[-1] + len(keys))
    return {
        "weight_channel": np.array(channels, np.uint32),
        "weight_key_offset": np.array(offsets, np.uint32),
        "weight_key_frames": np.concatenate([np.zeros(0, np.int64), *frames]).astype(np.uint16),
        "weight_values": np.concatenate([np.zeros(0), *values]).astype(np.float32),
    }


def _simplify(values: np.ndarray, tolerance: float) -> np.ndarray:
    """Sorted indices of the keys (first and last included) whose linear interpolation is
    within ``tolerance`` of every value."""
    keep = {0, len(values) - 1}
    spans = [(0, len(values) - 1)]
    while spans:
        a, b = spans.pop()
        if b - a < 2:
            continue
        t = np.arange(1, b - a) / (b - a)
        gap = np.abs(values[a + 1:b] - (values[a] + (values[b] - values[a]) * t))
        worst = int(np.argmax(gap))
        if gap[worst] > tolerance:
            middle = a + 1 + worst
            keep.add(middle)
            spans += [(a, middle), (middle, b)]
    return np.array(sorted(keep), np.int64)
