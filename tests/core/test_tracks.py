"""core.tracks: the shared key sampler against a plain per-key reference."""

from __future__ import annotations

import numpy as np
from sinewy.core.assets import ROTATION, SCALE, TRANSLATION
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
    if angle < 1e-6:  # (sin((1 - t) x) a + sin(t x) b) / sin x tends to lerp
        return a + t * (b - a)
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


def test_every_track_of_every_player_in_one_call() -> None:
    """``DecodedClip.tracks``: all channels' tracks at once, one frame per player (a row), the
    way a batch samples; against the per-key reference, before, inside and after the keys."""
    clip = synthetic_asset().clips[1]
    tracks = DecodedClip.from_clip(clip).tracks
    end = clip.duration * clip.sample_rate
    frames = np.array([-2.0, 0.0, 0.37, 3.5, end * 0.61, end, end + 4.0])[:, None]
    got = tracks.sample(tracks.seek(frames), frames)
    assert got.shape == (len(frames), len(tracks), 4)
    channels = np.asarray(clip.track_channel)
    order = np.argsort(channels, kind="stable")  # the set's tracks, by channel
    np.testing.assert_array_equal(tracks.track_channel, channels[order])
    for channel in (TRANSLATION, ROTATION, SCALE):
        span = tracks.channel_span(channel)
        assert np.all(tracks.track_channel[span] == channel)
        assert span.stop - span.start == np.count_nonzero(channels == channel)
    width = {TRANSLATION: 3, ROTATION: 4, SCALE: 3}
    for column, k in enumerate(order):
        f, v = clip.decode_track(int(k))
        w = width[int(channels[k])]
        for row, frame in enumerate(frames[:, 0]):
            want = _reference(f.astype(np.float64), v, frame, channels[k] == ROTATION)
            np.testing.assert_allclose(got[row, column, :w], want, atol=2e-6)
        np.testing.assert_array_equal(got[:, column, w:], 0.0)


def test_nearly_equal_and_opposite_rotation_keys() -> None:
    """Keys a hair apart (the small-angle weights) and keys on opposite hemispheres (the
    shorter arc) through the segment layout, against the float64 reference."""
    from sinewy.core.assets.clipcodec import ClipKeys
    from sinewy.core.tracks import ChannelKeys

    a = np.array([0.0, 0.0, np.sin(0.2), np.cos(0.2)])
    near = np.array([0.0, np.sin(2e-5), np.sin(0.2), np.cos(0.2)])
    near /= np.linalg.norm(near)
    far = -np.array([np.sin(0.7), 0.0, 0.0, np.cos(0.7)])  # its double cover: 0.7 rad away
    values = np.stack([a, near, far]).astype(np.float32)
    keys = ClipKeys(node=np.array([0]), channel=np.array([ROTATION]),
                    key_offset=np.array([0, 3]), frames=np.array([0, 4, 9]), values=values)
    track = ChannelKeys.from_keys(keys, ROTATION)
    at = np.linspace(-1.0, 10.0, 45)[:, None]
    got = track.sample(track.seek(at), at)[:, 0]
    want = np.array([_reference(np.array([0.0, 4.0, 9.0]), values, f, True) for f in at[:, 0]])
    np.testing.assert_allclose(got, want, atol=2e-6)
