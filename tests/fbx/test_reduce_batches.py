"""The reducer's batched evaluations: rotation-code neighbours decoded together, per-frame model
space checks over frame lists, and the bound on branching hierarchies (where subtrees, their
links and the removal caches matter)."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from sinewy.core.assets import ROTATION, TRANSLATION, Nodes, dequantise_rotations
from sinewy.core.assets import quantise_rotations as format_codes
from sinewy.fbx import reduce as r
from sinewy.fbx.scene import RawClip
from test_reduce import error_mm


def tree(n: int, frames: int, seed: int) -> tuple[Nodes, RawClip]:
    """``n`` nodes, each parented to a random earlier one (branching), rotating and moving."""
    rng = np.random.default_rng(seed)
    parents = np.array([-1] + [int(rng.integers(0, i)) for i in range(1, n)], np.int32)
    depth = np.zeros(n, int)
    for i in range(1, n):
        depth[i] = depth[parents[i]] + 1
    order = np.argsort(depth, kind="stable")  # depth order, parents before children
    remap = np.empty(n, int)
    remap[order] = np.arange(n)
    parents = np.array([-1 if parents[i] < 0 else remap[parents[i]] for i in order], np.int32)
    depth = depth[order]
    levels = np.array([[np.searchsorted(depth, d), np.searchsorted(depth, d, "right")]
                       for d in range(depth.max() + 1)], np.int32)
    t = rng.uniform(-0.3, 0.3, (n, 3)).astype(np.float32)
    rest = np.tile(np.float32([0, 0, 0, 1]), (n, 1))
    nodes = Nodes([f"n{i}" for i in range(n)], parents, levels, t, rest,
                  np.ones((n, 3), np.float32), np.ones(n, bool))
    time = np.arange(frames) / 24.0
    angle = rng.uniform(0, 0.8, n) * np.sin(2 * np.pi * rng.uniform(0.1, 1.0, n) * time[:, None])
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    rotation = np.concatenate([np.sin(angle / 2)[..., None] * axis,
                               np.cos(angle / 2)[..., None]], -1).astype(np.float32)
    translation = np.repeat(t[None], frames, axis=0)
    translation[:, 1:3, 0] += 0.05 * np.sin(time)[:, None]  # two moving nodes
    scale = np.ones((frames, n, 3), np.float32)
    return nodes, RawClip("clip", 0.0, (frames - 1) / 24.0, 24.0, 24.0, translation, rotation,
                          scale)


def test_rotation_codes_are_the_closest_of_their_neighbours() -> None:
    rng = np.random.default_rng(3)
    q = rng.normal(size=(200, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)

    def closeness(codes: np.ndarray) -> np.ndarray:
        d = dequantise_rotations(codes).astype(np.float64)
        return np.abs(np.sum(d / np.linalg.norm(d, axis=1, keepdims=True) * q, axis=1))

    chosen = r._quantise_rotations(q)
    best = closeness(chosen)
    plain = format_codes(q)
    assert np.all(best >= closeness(plain))
    assert np.any(best > closeness(plain))  # moving a code does pay
    for step in itertools.product((-1, 0, 1), repeat=3):
        moved = plain.astype(np.int64)
        moved[:, :3] = np.clip(moved[:, :3] + step, 0, 65535)
        assert np.all(closeness(moved.astype(np.uint16)) <= best)
    assert np.all(np.abs(chosen[:, :3].astype(int) - plain[:, :3]) <= 1)
    assert np.array_equal(chosen[:, 3], plain[:, 3])


def test_frame_lists_give_the_errors_of_single_frames(monkeypatch) -> None:
    nodes, raw = tree(9, 12, seed=5)
    channels = dict(zip((TRANSLATION, ROTATION, r.SCALE),
                        r._raw_channels(raw, nodes), strict=True))
    tracks = r._lossless_tracks(channels, nodes)
    refiner = r._Refiner(tracks, channels, nodes, 1e-4, r.SHELL_DISTANCE_M)
    frames = np.array([1, 4, 5, 10, 4])  # any frames, repeats too
    rotations = np.tile(np.float32([0, np.sin(0.2), 0, np.cos(0.2)]), (len(frames), 1))
    for node in (0, 1, 8):
        errors, (local, world) = refiner._errors(node, ROTATION, frames, rotations)
        for i, f in enumerate(frames):
            one, (local1, world1) = refiner._try(node, ROTATION, slice(f, f + 1),
                                                 rotations[i:i + 1])
            assert errors[i] == one
            assert np.array_equal(local[i], local1[0]) and np.array_equal(world[i], world1[0])
        assert errors.max() > 0
        monkeypatch.setattr(r, "_BATCH_CELLS", 7)  # long frame lists go in parts
        assert np.array_equal(refiner._frame_errors(node, ROTATION, frames, rotations), errors)


@settings(max_examples=12, deadline=None)
@given(n=st.integers(3, 14), frames=st.integers(3, 40), bound=st.sampled_from([0.05, 0.1, 1.0]),
       seed=st.integers(0, 10_000))
def test_bound_holds_on_branching_trees(n: int, frames: int, bound: float, seed: int) -> None:
    nodes, raw = tree(n, frames, seed)
    clip, report = r.reduce_clip(raw, nodes, max_error_mm=bound)
    assert error_mm(nodes, raw, clip) <= bound
    assert report["max_error_mm"] <= bound
    lossless = r.reduce_clip(raw, nodes, max_error_mm=0.0)[1]
    assert report["bytes_stored"] <= lossless["bytes_stored"]


def test_reused_removal_errors_equal_recomputed_ones(monkeypatch) -> None:
    """Key removals reuse their last evaluation while no commit touched their node's ancestors
    or subtree: the clip is the one that re-evaluating after every commit gives."""
    scenes = [tree(12, 30, seed) for seed in (0, 7)]  # seeds where a too small set shows
    reused = [r.reduce_clip(raw, nodes)[0] for nodes, raw in scenes]
    commit = r._Refiner._commit

    def commit_everywhere(self, *args) -> None:
        commit(self, *args)
        self.changed[:] = self.commits  # every commit invalidates every evaluation

    monkeypatch.setattr(r._Refiner, "_commit", commit_everywhere)
    for (nodes, raw), clip in zip(scenes, reused, strict=True):
        recomputed = r.reduce_clip(raw, nodes)[0]
        for name in r.CLIP_ARRAYS:
            assert np.array_equal(getattr(clip, name), getattr(recomputed, name)), name
        assert clip.key_offset[-1] < 12 * 30  # keys were removed
