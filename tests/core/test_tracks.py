"""core.tracks: the shared key sampler against a plain per-key reference."""

from __future__ import annotations

import numpy as np
from sinewy.core.assets import ROTATION, TRANSLATION
from sinewy.core.assets.synthetic import synthetic_asset
from sinewy.core.tracks import DecodedClip, sample_track


def _reference(frames: np.ndarray, values: np.ndarray, at: float, rotation: bool) -> np.ndarray:
    """Hold outside the keys; lerp, or textbook slerp along the shorter arc, between them."""
    if at <= frames[0]:
        return values[0]
    if at >= frames[-1]:
        return values[-1]
    i = int(np.searchsorted(frames, at, side="right") - 1)
    t = (at - frames[i]) / (frames[i + 1] - frames[i])
    a, b = values[i].astype(np.float64), values[i + 1].astype(np.float64)
    if not rotation:
        return a + t * (b - a)
    if np.dot(a, b) < 0:
        b = -b
    angle = np.arccos(min(1.0, np.dot(a, b)))
    if angle < 1e-6:
        return a
    return (np.sin((1 - t) * angle) * a + np.sin(t * angle) * b) / np.sin(angle)


def test_sample_track_holds_outside_and_interpolates_inside() -> None:
    rng = np.random.default_rng(3)
    frames = np.array([2.0, 5.0, 6.0, 11.0])
    vectors = rng.normal(size=(4, 3)).astype(np.float32)
    quats = rng.normal(size=(4, 4))
    quats = (quats / np.linalg.norm(quats, axis=1, keepdims=True)).astype(np.float32)
    at = np.linspace(-1.0, 13.0, 57)
    for values, rotation in ((vectors, False), (quats, True)):
        got = sample_track(frames, values, at, rotation=rotation)
        want = np.array([_reference(frames, values, a, rotation) for a in at])
        np.testing.assert_allclose(got, want, atol=2e-6)
    one = sample_track(frames[:1], vectors[:1], at, rotation=False)
    np.testing.assert_array_equal(one, np.broadcast_to(vectors[0], (len(at), 3)))


def test_decoded_channels_sample_every_track_at_its_own_frame() -> None:
    """A cursor per track, and one frame per track (what a batched player passes)."""
    clip = synthetic_asset().clips[1]
    decoded = DecodedClip.from_clip(clip)
    for channel in (TRANSLATION, ROTATION):
        keys = decoded.channels[channel]
        assert len(keys) and not keys.values.flags.writeable
        frames = np.linspace(-0.5, clip.duration * clip.sample_rate + 1, len(keys))
        cursor = keys.advance(keys.seek(0.0), frames)
        np.testing.assert_array_equal(cursor, keys.seek(frames))
        got = keys.sample(cursor, frames)
        track_ids = np.flatnonzero(np.asarray(clip.track_channel) == channel)
        for row, k in enumerate(track_ids):
            f, v = clip.decode_track(int(k))
            want = _reference(f.astype(np.float64), v, frames[row], channel == ROTATION)
            np.testing.assert_allclose(got[row], want, atol=2e-6)
