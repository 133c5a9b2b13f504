"""``reduce_clip`` on synthetic hierarchies, every clip measured by the independent error of
``tests/clip_error.py`` through the runtime sampler: the lossless path, rest and constant
channels, the bound down deep chains and over branching trees (after quantisation too), float
tracks, the fallback of the final check, bad input and the work budget."""

from __future__ import annotations

import time

import numpy as np
import pytest
from clip_error import frame_errors
from clip_playback import played
from hypothesis import given, settings
from hypothesis import strategies as st
from sinewy.core.assets import ROTATION, SCALE, TRANSLATION, Clip, Nodes
from sinewy.core.assets.clipcodec import RAW, storage_layout
from sinewy.offline import reduce as reduction
from sinewy.offline.reduce import WORK_LIMIT, check_work, reduce_clip
from sinewy.offline.reduce import fit as fitting
from sinewy.offline.scene import RawClip


def chain(n: int, frames: int, *, bone: float = 0.2, amplitude: float = 0.5, hz: float = 0.4,
          seed: int = 0, moving_root: bool = True) -> tuple[Nodes, RawClip]:
    """A chain of ``n`` nodes ``bone`` m apart, each rotating smoothly about its own axis."""
    rng = np.random.default_rng(seed)
    parents = np.arange(-1, n - 1, dtype=np.int32)
    levels = np.array([[i, i + 1] for i in range(n)], np.int32)
    t = np.zeros((n, 3), np.float32)
    t[1:, 1] = bone
    r = np.tile(np.float32([0, 0, 0, 1]), (n, 1))
    s = np.ones((n, 3), np.float32)
    nodes = Nodes([f"n{i}" for i in range(n)], parents, levels, t, r, s, np.ones(n, bool))
    seconds = np.arange(frames) / 24.0
    angle = amplitude * np.sin(2 * np.pi * hz * seconds[:, None] + rng.uniform(0, 6, n))
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    rotation = np.concatenate([np.sin(angle / 2)[..., None] * axis,
                               np.cos(angle / 2)[..., None]], -1).astype(np.float32)
    translation = np.repeat(t[None], frames, axis=0)
    if moving_root:
        translation[:, 0, 0] = np.sin(seconds)
    scale = np.ones((frames, n, 3), np.float32)
    raw = RawClip("clip", 0.0, (frames - 1) / 24.0, 24.0, 24.0, translation, rotation, scale)
    return nodes, raw


def tree(n: int, frames: int, seed: int, *, noise: float = 0.0) -> tuple[Nodes, RawClip]:
    """``n`` nodes, each parented to a random earlier one, rotating, two of them moving and one
    scaling; ``noise`` (radians) jitters every rotation as motion capture does."""
    rng = np.random.default_rng(seed)
    parents = np.array([-1] + [int(rng.integers(0, i)) for i in range(1, n)], np.int32)
    depth = np.zeros(n, int)
    for i in range(1, n):
        depth[i] = depth[parents[i]] + 1
    order = np.argsort(depth, kind="stable")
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
    seconds = np.arange(frames) / 24.0
    angle = rng.uniform(0, 0.8, n) * np.sin(2 * np.pi * rng.uniform(0.1, 1.0, n)
                                             * seconds[:, None])
    angle = angle + noise * rng.normal(size=angle.shape)
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    rotation = np.concatenate([np.sin(angle / 2)[..., None] * axis,
                               np.cos(angle / 2)[..., None]], -1).astype(np.float32)
    translation = np.repeat(t[None], frames, axis=0)
    translation[:, 1:3, 0] += 0.05 * np.sin(seconds)[:, None]
    scale = np.ones((frames, n, 3), np.float32)
    scale[:, n - 1] = 1.0 + 0.2 * np.sin(seconds)[:, None]
    return nodes, RawClip("clip", 0.0, (frames - 1) / 24.0, 24.0, 24.0, translation, rotation,
                          scale)


def error_mm(nodes: Nodes, raw: RawClip, clip: Clip) -> float:
    """The independent error of ``clip`` against the raw clip, mm, every frame and node."""
    rest = (nodes.translation, nodes.rotation, nodes.scale)
    reference = (raw.translation, raw.rotation, raw.scale)
    return float(frame_errors(nodes.parents, rest, reference, played(clip, nodes)).max()) * 1e3


def test_lossless_keeps_every_key_as_float() -> None:
    nodes, raw = chain(5, 40)
    raw.scale[:, 3] = 2.0  # constant, not the rest pose: one key
    clip, report = reduce_clip(raw, nodes, max_error_mm=0.0)
    layout = storage_layout(clip)
    assert (layout.coding == RAW).all()
    tracks = {(int(n), int(c)): k for k, (n, c) in
              enumerate(zip(clip.track_node, clip.track_channel, strict=True))}
    assert set(tracks) == {(i, ROTATION) for i in range(5)} | {(0, TRANSLATION), (3, SCALE)}
    for (node, channel), k in tracks.items():
        frames, values = clip.decode_track(k)
        source = (raw.translation, raw.rotation, raw.scale)[channel][:, node]
        if (node, channel) == (3, SCALE):
            assert len(frames) == 1 and np.all(values == 2.0)
        else:
            assert np.array_equal(frames, np.arange(40)) and np.array_equal(values, source)
    assert report["dropped"] == 15 - 7 and report["constant"] == 1
    assert report["bytes_stored"] == clip.stored_bytes
    assert error_mm(nodes, raw, clip) < 2e-4  # float32 slerp rounding between keys


@pytest.mark.parametrize("quantise", [True, False])
def test_bound_holds_down_a_deep_chain(quantise: bool) -> None:
    nodes, raw = chain(10, 120, amplitude=0.3, hz=0.05)  # slow: keys can go
    clip, report = reduce_clip(raw, nodes, max_error_mm=0.1, quantise=quantise)
    measured = error_mm(nodes, raw, clip)
    assert measured <= 0.1
    assert report["max_error_mm"] == pytest.approx(measured, abs=1e-4)
    lossless = reduce_clip(raw, nodes, max_error_mm=0.0)[1]["bytes_stored"]
    assert report["bytes_stored"] < (0.1 if quantise else 0.5) * lossless
    assert (storage_layout(clip).coding != RAW).any() == quantise
    if not quantise:  # float32 values: the saving is in the keys
        assert report["keys_out"] < 0.2 * report["keys_in"]


def test_looser_bound_stores_less() -> None:
    nodes, raw = chain(6, 120)
    sizes = [reduce_clip(raw, nodes, max_error_mm=e)[1]["bytes_stored"] for e in (0.01, 0.1, 1)]
    assert sizes[0] > sizes[1] > sizes[2]


def test_still_nodes_are_dropped_or_held() -> None:
    nodes, raw = chain(4, 30, moving_root=False)
    raw.rotation[:, 2] = nodes.rotation[2]  # the rest pose throughout: no track
    raw.rotation[:, 3] = [0, np.sin(0.3), 0, np.cos(0.3)]  # still, not at rest: one key
    raw.rotation[:, 1] += np.float32(1e-9)  # exactly-constant tests fail, the bound does not
    clip, report = reduce_clip(raw, nodes)
    per_node = dict(zip(clip.track_node.tolist(), storage_layout(clip).counts.tolist(),
                        strict=True))
    assert 2 not in per_node
    assert per_node[3] == 1
    assert error_mm(nodes, raw, clip) <= 0.1
    assert report["rotation_only"] >= 1


def test_a_far_lever_needs_a_fine_grid() -> None:
    """A 40 m lever: the grid of the root rotation must be fine enough for the far end."""
    nodes, raw = chain(3, 30, bone=40.0, amplitude=0.2, moving_root=False)
    near_nodes, near_raw = chain(3, 30, bone=0.4, amplitude=0.2, moving_root=False)
    steps = []
    for n, r in ((nodes, raw), (near_nodes, near_raw)):
        clip, _ = reduce_clip(r, n, max_error_mm=0.1)
        assert error_mm(n, r, clip) <= 0.1
        root = int(np.flatnonzero((clip.track_node == 0) & (clip.track_channel == ROTATION))[0])
        steps.append(int(clip.tracks["step"][root]))
    assert steps[0] >= steps[1] + 8 * 6  # 100 times the lever: about 6.6 octaves finer


@settings(max_examples=12, deadline=None)
@given(n=st.integers(2, 7), frames=st.integers(2, 50), amplitude=st.floats(0.0, 2.0),
       bone=st.floats(0.01, 2.0), bound=st.sampled_from([0.01, 0.1, 1.0]),
       seed=st.integers(0, 1000))
def test_bound_always_holds_on_chains(n: int, frames: int, amplitude: float, bone: float,
                                      bound: float, seed: int) -> None:
    nodes, raw = chain(n, frames, bone=bone, amplitude=amplitude, seed=seed)
    clip, report = reduce_clip(raw, nodes, max_error_mm=bound)
    assert error_mm(nodes, raw, clip) <= bound
    assert report["keys_out"] <= report["keys_in"]
    assert clip.frames == frames


@settings(max_examples=10, deadline=None)
@given(n=st.integers(3, 14), frames=st.integers(3, 60), bound=st.sampled_from([0.05, 0.1, 1.0]),
       noise=st.sampled_from([0.0, 0.002]), seed=st.integers(0, 10_000))
def test_bound_holds_on_branching_trees(n: int, frames: int, bound: float, noise: float,
                                        seed: int) -> None:
    nodes, raw = tree(n, frames, seed, noise=noise)
    clip, report = reduce_clip(raw, nodes, max_error_mm=bound)
    assert error_mm(nodes, raw, clip) <= bound
    assert report["max_error_mm"] <= bound
    lossless = reduce_clip(raw, nodes, max_error_mm=0.0)[1]
    assert report["bytes_stored"] < lossless["bytes_stored"]


@pytest.mark.parametrize(("looser", "rounds", "fallback"), [
    (2.5, 1, ("budget / 2", "budget / 4")), (40.0, 3, ("lossless",))])
def test_a_final_check_that_fails_falls_back(monkeypatch, looser: float, rounds: int,
                                             fallback: tuple[str, ...]) -> None:
    """Fits that break the bound (tolerances planted ``looser`` times too loose) never ship:
    the rounds fail the exact check, then halved budgets are tried, the lossless clip last."""
    nodes, raw = tree(8, 40, seed=3)
    monkeypatch.setattr(reduction.reducer, "ROUNDS", rounds)
    monkeypatch.setattr(reduction.reducer, "SHORT_ROUNDS", rounds)
    fit_channel = fitting.fit_channel

    def loose(channel, nodes_, values, rest, tolerance, quantised):
        return fit_channel(channel, nodes_, values, rest, tolerance * looser, quantised)

    monkeypatch.setattr(reduction.reducer, "fit_channel", loose)
    clip, report = reduce_clip(raw, nodes)
    assert report["fallback"] in fallback
    assert (storage_layout(clip).coding == RAW).all() == (fallback == ("lossless",))
    assert error_mm(nodes, raw, clip) <= 0.1


def test_motion_capture_noise_is_stored_every_frame_within_the_bound() -> None:
    nodes, raw = tree(12, 200, seed=5, noise=0.01)
    clip, report = reduce_clip(raw, nodes)
    assert error_mm(nodes, raw, clip) <= 0.1
    assert report["bytes_raw"] / report["bytes_stored"] > 4


def test_long_clips_reduce_in_linear_time() -> None:
    """Doubling the frames about doubles the work (within noise: at most 3.5x)."""
    seconds = []
    for frames in (2000, 4000):
        nodes, raw = tree(6, frames, seed=1, noise=0.003)
        start = time.process_time()
        clip, _ = reduce_clip(raw, nodes)
        seconds.append(time.process_time() - start)
        assert clip.frames == frames
    assert seconds[1] < 3.5 * seconds[0]


def test_work_past_the_budget_is_refused_before_it_starts() -> None:
    nodes, raw = chain(4, 10)
    frames = WORK_LIMIT // len(nodes) // 4 + 1
    big = RawClip("long", 0.0, 1.0, 24.0, 24.0, np.zeros((frames, 4, 3), np.float32),
                  np.zeros((frames, 4, 4), np.float32), np.zeros((frames, 4, 3), np.float32))
    check_work([raw], nodes, 0.1)
    with pytest.raises(ValueError, match=rf"4 clips of {4 * frames} frames in all on 4 nodes are "
                       rf"{16 * frames} node-frames, past the reduction budget of "
                       rf"{WORK_LIMIT} per file \(convert with --max-error 0"):
        check_work([big] * 4, nodes, 0.1)
    check_work([big] * 4, nodes, 0.0)  # lossless: linear and cheap, no budget


def test_bad_input_is_named() -> None:
    nodes, raw = chain(3, 10)
    raw.rotation = raw.rotation[:, :2]
    with pytest.raises(ValueError, match=r"clip 'clip': rotation has shape \(10, 2, 4\)"):
        reduce_clip(raw, nodes)
    nodes, raw = chain(3, 10)
    raw.translation[4, 1, 0] = np.nan
    with pytest.raises(ValueError, match="translation holds non-finite"):
        reduce_clip(raw, nodes)
    nodes, raw = chain(3, 10)
    raw.rotation[2, 0] = 0
    with pytest.raises(ValueError, match="zero-length quaternions"):
        reduce_clip(raw, nodes)
    nodes, raw = chain(3, 10)
    with pytest.raises(ValueError, match="max_error_mm nan: expected a distance"):
        reduce_clip(raw, nodes, max_error_mm=float("nan"))
    with pytest.raises(ValueError, match="max_error_mm -1"):
        reduce_clip(raw, nodes, max_error_mm=-1)


def test_pinned_blas_reduces_to_the_same_keys(monkeypatch) -> None:
    """The converter pins BLAS (``sinewy.core.blas``): on numpy's 2 threads and on 1 the
    reduction keeps the same keys, whose values agree to float32 rounding."""
    from sinewy.core import blas
    from threadpoolctl import threadpool_limits

    nodes, raw = tree(40, 200, seed=5, noise=0.002)
    monkeypatch.setattr(blas, "_pinned", None)
    with threadpool_limits(limits=2, user_api="blas"):
        two, _ = reduce_clip(raw, nodes, max_error_mm=0.1, quantise=False)
        blas.pin_blas_threads(1)
        one, _ = reduce_clip(raw, nodes, max_error_mm=0.1, quantise=False)
    np.testing.assert_array_equal(one.track_node, two.track_node)
    for k in range(len(one.track_node)):
        (f1, v1), (f2, v2) = one.decode_track(k), two.decode_track(k)
        np.testing.assert_array_equal(f1, f2)
        np.testing.assert_allclose(v1, v2, rtol=0, atol=1e-6)
    assert error_mm(nodes, raw, one) <= 0.1
