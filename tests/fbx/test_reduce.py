"""``reduce_clip`` on synthetic hierarchies: the lossless path, rest and constant channels, the
model-space bound down deep chains (after quantisation too), the float fallback, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sinewy.core.assets import ROTATION, SCALE, TRANSLATION, Nodes
from sinewy.fbx.reduce import (
    clip_bytes,
    decode_tracks,
    model_space_error,
    reduce_clip,
)
from sinewy.fbx.scene import RawClip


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
    time = np.arange(frames) / 24.0
    angle = amplitude * np.sin(2 * np.pi * hz * time[:, None] + rng.uniform(0, 6, n))
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    rotation = np.concatenate([np.sin(angle / 2)[..., None] * axis,
                               np.cos(angle / 2)[..., None]], -1).astype(np.float32)
    translation = np.repeat(t[None], frames, axis=0)
    if moving_root:
        translation[:, 0, 0] = np.sin(time)
    scale = np.ones((frames, n, 3), np.float32)
    raw = RawClip("clip", 0.0, (frames - 1) / 24.0, 24.0, 24.0, translation, rotation, scale)
    return nodes, raw


def error_mm(nodes: Nodes, raw: RawClip, clip) -> float:
    decoded = decode_tracks(clip, nodes, raw.rotation.shape[0])
    reference = (raw.translation, raw.rotation, raw.scale)
    return float(model_space_error(nodes, reference, decoded).max() * 1000)


def test_lossless_keeps_every_key_as_float() -> None:
    nodes, raw = chain(5, 40)
    raw.scale[:, 3] = 2.0  # constant, not the rest pose: one key
    clip, report = reduce_clip(raw, nodes, max_error_mm=0.0)
    assert not clip.track_quantised.any()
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
    assert report["bytes_stored"] == clip_bytes(clip)
    assert report["max_error_mm"] < 2e-4  # float32 slerp rounding at the keys


@pytest.mark.parametrize("quantise", [True, False])
def test_bound_holds_down_a_deep_chain(quantise: bool) -> None:
    nodes, raw = chain(10, 120, amplitude=0.3, hz=0.05)  # slow: keys can go
    clip, report = reduce_clip(raw, nodes, max_error_mm=0.1, quantise=quantise)
    measured = error_mm(nodes, raw, clip)
    assert measured <= 0.1
    assert report["max_error_mm"] == pytest.approx(measured, abs=1e-9)
    assert report["keys_out"] < 0.5 * 11 * 120
    assert clip.track_quantised.any() == quantise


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
    per_node = {int(n): int(clip.key_offset[k + 1] - clip.key_offset[k])
                for k, n in enumerate(clip.track_node)}
    assert 2 not in per_node
    assert per_node[3] == 1
    assert error_mm(nodes, raw, clip) <= 0.1
    assert report["rotation_only"] >= 1


def test_quantisation_that_breaks_the_bound_falls_back_to_float() -> None:
    # A 40 m lever: 16-bit rotations move the far end by more than 0.1 mm.
    nodes, raw = chain(3, 30, bone=40.0, amplitude=0.2, moving_root=False)
    clip, _ = reduce_clip(raw, nodes, max_error_mm=0.1, quantise=True)
    root = [k for k in range(clip.track_count)
            if clip.track_node[k] == 0 and clip.track_channel[k] == ROTATION]
    assert root and not clip.track_quantised[root[0]]
    assert error_mm(nodes, raw, clip) <= 0.1


@settings(max_examples=15, deadline=None)
@given(n=st.integers(2, 7), frames=st.integers(2, 50), amplitude=st.floats(0.0, 2.0),
       bone=st.floats(0.01, 2.0), bound=st.sampled_from([0.01, 0.1, 1.0]),
       seed=st.integers(0, 1000))
def test_bound_always_holds(n: int, frames: int, amplitude: float, bone: float, bound: float,
                            seed: int) -> None:
    nodes, raw = chain(n, frames, bone=bone, amplitude=amplitude, seed=seed)
    clip, report = reduce_clip(raw, nodes, max_error_mm=bound)
    assert error_mm(nodes, raw, clip) <= bound
    assert report["keys_out"] <= report["keys_in"]
    assert clip.key_frames.max(initial=0) <= frames - 1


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
