"""Clip tracks decoded for sampling, and the one key-interpolation kernel.

The converter (key reduction and its error checks) and the runtime (``sinewy.anim``) both sample
tracks through these functions, so the error the converter measures is the error the runtime
shows. Between keys, translation and scale lerp and rotation slerps along the shorter arc
(``sinewy.core.math``); before the first key and after the last the value holds.

``DecodedClip.from_clip`` decodes a stored clip once (dequantising keys) into one immutable
``ChannelKeys`` per channel, and one holding every track of every channel (``tracks``, the fused
pass a batch of players samples in one call), which any number of players share; a player keeps
only its cursor (the segment each track sampled last), as ozz-animation splits ``Animation`` from
its sampling context.

Decoding also lays out each key's segment (to the next key of its track) for sampling: its frame
and ``1 / span``, both keys (the next one on the first's hemisphere for rotations) and the
slerp angle. Sampling is then a handful of array calls over all tracks at once, whatever their
channel: ``v0 sin((1 - t) a) / sin a + v1 sin(t a) / sin a``, where vector tracks take a tiny
angle (``MIN_ANGLE``), whose weights equal lerp's to 1e-9.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sinewy.core.assets import ROTATION, SCALE, TRANSLATION, Clip
from sinewy.core.assets.clipcodec import ClipKeys
from sinewy.core.math import lerp, slerp

#: ``ChannelKeys.from_keys(keys, ALL_CHANNELS)``: every track of a clip, by channel (T, R, S).
ALL_CHANNELS = -1
#: Value width of each channel's keys (every track is 4 wide in an ``ALL_CHANNELS`` set).
CHANNEL_WIDTH = {TRANSLATION: 3, ROTATION: 4, SCALE: 3, ALL_CHANNELS: 4}
#: Segments at a smaller angle (radians) blend with this one, as do vector tracks: the weights
#: then differ from lerp's by under angle^2 / 6 (2e-9), below float32's resolution.
MIN_ANGLE = 1e-4


def interpolate(v0: np.ndarray, v1: np.ndarray, t: np.ndarray | float, *, rotation: bool,
                out: np.ndarray | None = None) -> np.ndarray:
    """Between two keys: lerp for vectors, shortest-path slerp for xyzw quaternions."""
    return slerp(v0, v1, t, out=out) if rotation else lerp(v0, v1, t, out=out)


def interpolate_keys(frames: np.ndarray, values: np.ndarray, i0: np.ndarray, i1: np.ndarray,
                     at: np.ndarray | float, *, rotation: bool,
                     out: np.ndarray | None = None) -> np.ndarray:
    """Values at frame positions ``at`` between keys ``i0`` and ``i1`` (rows of ``frames`` and
    ``values``; ``i1 == i0`` holds the key). ``at`` is a scalar or one position per row."""
    f0, f1 = frames[i0], frames[i1]
    span = np.where(f1 > f0, f1 - f0, 1.0)
    t = np.clip((at - f0) / span, 0.0, 1.0).astype(values.dtype)
    return interpolate(values[i0], values[i1], t, rotation=rotation, out=out)


def sample_track(frames: np.ndarray, values: np.ndarray, at: np.ndarray, *,
                 rotation: bool) -> np.ndarray:
    """One track's values ``(len(at), width)`` at frame positions ``at`` (keys at ``frames``)."""
    frames = np.asarray(frames, dtype=np.float64)
    at = np.asarray(at, dtype=np.float64)
    last = len(frames) - 1
    i0 = np.clip(np.searchsorted(frames, at, side="right") - 1, 0, max(last - 1, 0))
    i1 = np.minimum(i0 + 1, last)
    return interpolate_keys(frames, np.asarray(values, dtype=np.float32), i0, i1, at,
                            rotation=rotation)


@dataclass(frozen=True, eq=False)
class ChannelKeys:
    """Every track of one channel of a clip, decoded and packed; immutable and shared.

    Track ``k`` animates channel ``track_channel[k]`` of node ``nodes[k]``; its keys are rows
    ``start[k]:end[k]`` of ``frames`` (float64 key frame numbers) and ``values`` (float32
    ``(keys, width)``). A cursor is an intp array with, per track, the row of the key that
    starts the segment being sampled. ``channel`` is the channel of every track, or
    ``ALL_CHANNELS`` for a set of every track of a clip (ordered by channel, 4 wide).
    """

    channel: int
    nodes: np.ndarray
    track_channel: np.ndarray
    start: np.ndarray
    end: np.ndarray
    frames: np.ndarray
    values: np.ndarray
    packed: np.ndarray  # frames shifted by track so that they increase over the whole array
    shift: np.ndarray  # each track's shift of ``packed``
    last_segment: np.ndarray  # the last row a cursor may hold: the track's last key, held
    timing: np.ndarray  # float64 (keys, 2): per segment, its first key's frame and 1 / its span
    segments: np.ndarray  # float32 (keys, 10): per segment, v0 (4), v1 (4), angle, 1 / sin(angle)

    @classmethod
    def from_clip(cls, clip: Clip, channel: int) -> ChannelKeys:
        """Decode the tracks of ``channel`` of ``clip`` (dequantised to float32)."""
        return cls.from_keys(clip.decode(), channel)

    @classmethod
    def from_keys(cls, keys: ClipKeys, channel: int) -> ChannelKeys:
        """The tracks of ``channel`` of a decoded clip (``Clip.decode()``), or every track with
        ``ALL_CHANNELS``."""
        if channel == ALL_CHANNELS:
            tracks = np.argsort(keys.channel, kind="stable")
        else:
            tracks = np.flatnonzero(keys.channel == channel)
        counts = (keys.key_offset[tracks + 1] - keys.key_offset[tracks]).astype(np.intp)
        rows = np.repeat(keys.key_offset[tracks] - np.cumsum(counts) + counts, counts) + \
            np.arange(counts.sum())
        start = (np.cumsum(counts) - counts).astype(np.intp)
        flat = keys.frames[rows].astype(np.float64)
        stride = (flat.max() + 2.0) if len(flat) else 1.0
        shift = np.arange(len(tracks)) * stride
        track_channel = keys.channel[tracks].astype(np.intp)
        timing, segments = _segments(flat, keys.values[rows], counts, track_channel == ROTATION)
        arrays = dict(
            nodes=keys.node[tracks].astype(np.intp), track_channel=track_channel, start=start,
            end=start + counts, frames=flat,
            values=np.ascontiguousarray(keys.values[rows, :CHANNEL_WIDTH[channel]]),
            packed=flat + np.repeat(shift, counts), shift=shift,
            last_segment=np.maximum(start + counts - 1, start), timing=timing,
            segments=segments)
        for array in arrays.values():
            array.flags.writeable = False
        return cls(channel=channel, **arrays)

    def __len__(self) -> int:
        return len(self.nodes)

    @property
    def rotation(self) -> bool:
        """Whether the values are quaternions (slerped) rather than vectors (lerped)."""
        return self.channel == ROTATION

    def seek(self, frame: np.ndarray | float) -> np.ndarray:
        """A new cursor onto the segment holding ``frame`` (a scalar, or one frame per track;
        ``(M, 1)`` frames give ``(M, tracks)`` cursors)."""
        found = self.packed.searchsorted(frame + self.shift, side="right")
        found -= 1
        np.maximum(found, self.start, out=found)
        return np.minimum(found, self.last_segment, out=found)

    def advance(self, cursor: np.ndarray, frame: np.ndarray | float, steps: int = 4) -> np.ndarray:
        """``cursor`` moved forward to ``frame`` a key at a time (a seek when that takes longer
        than ``steps`` keys); returns the new cursor."""
        if not len(self.nodes):
            return cursor
        for _ in range(steps):
            nxt = cursor + 1
            move = (nxt <= self.last_segment) & (
                self.frames[np.minimum(nxt, len(self.frames) - 1)] <= frame)
            if not move.any():
                return cursor
            cursor = np.where(move, nxt, cursor)
        return self.seek(frame)

    def sample(self, cursor: np.ndarray, frame: np.ndarray | float,
               out: np.ndarray | None = None) -> np.ndarray:
        """Every track's value at ``frame`` from the segments of ``cursor``: ``(..., tracks,
        width)`` for a cursor ``(..., tracks)`` (into ``out`` when given). Lerp for vectors,
        shortest-arc slerp for rotations, held outside the keys."""
        timing = self.timing.take(cursor, axis=0)  # (take: far faster than [cursor])
        t = np.subtract(frame, timing[..., 0])
        np.multiply(t, timing[..., 1], out=t)
        np.minimum(np.maximum(t, 0.0, out=t), 1.0, out=t)
        segment = self.segments.take(cursor, axis=0)
        angle = segment[..., 8]
        late = np.multiply(angle, t, dtype=np.float32)
        early = np.subtract(angle, late)
        inv_sin = segment[..., 9]
        np.multiply(np.sin(early, out=early), inv_sin, out=early)
        np.multiply(np.sin(late, out=late), inv_sin, out=late)
        width = self.values.shape[1]
        out = np.multiply(segment[..., :width], early[..., None], out=out)
        out += segment[..., 4:4 + width] * late[..., None]
        return out

    def channel_span(self, channel: int) -> slice:
        """The tracks of ``channel`` (a slice: tracks are ordered by channel)."""
        lo, hi = np.searchsorted(self.track_channel, (channel, channel + 1))
        return slice(int(lo), int(hi))


def _segments(frames: np.ndarray, values: np.ndarray, counts: np.ndarray,
              rotation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The sampling layout of packed keys (see ``ChannelKeys.timing`` and ``segments``): each
    key with the next key of its track; a track's last key holds (``1 / span`` 0, v1 = v0)."""
    rows = len(frames)
    index = np.arange(rows)
    last = np.repeat(np.cumsum(counts) - 1, counts)
    following = np.minimum(index + 1, last)
    span = frames[following] - frames
    inverse = np.zeros(rows)
    np.divide(1.0, span, out=inverse, where=span > 0)
    v0 = np.zeros((rows, 4))
    v0[:, :values.shape[1]] = values
    v1 = v0[following]
    turning = np.repeat(rotation, counts)
    dot = np.einsum("ij,ij->i", v0, v1)
    v1[turning & (dot < 0)] *= -1.0  # the shorter arc
    angle = np.where(turning, np.arccos(np.minimum(np.abs(dot), 1.0)), 0.0)
    np.maximum(angle, MIN_ANGLE, out=angle)
    timing = np.stack([frames, inverse], axis=1)
    segments = np.concatenate([v0, v1, angle[:, None], 1.0 / np.sin(angle)[:, None]], axis=1)
    return timing, segments.astype(np.float32)


@dataclass(frozen=True, eq=False)
class DecodedClip:
    """A clip decoded once for sampling: its timing and one ``ChannelKeys`` per channel."""

    name: str
    duration: float
    sample_rate: float
    translation: ChannelKeys
    rotation: ChannelKeys
    scale: ChannelKeys
    tracks: ChannelKeys  # every track, by channel (``ALL_CHANNELS``): what a batch samples

    @classmethod
    def from_clip(cls, clip: Clip) -> DecodedClip:
        """Decode every track of ``clip`` (the whole clip at once: ``Clip.decode()``)."""
        return cls.from_keys(clip.name, float(clip.duration), float(clip.sample_rate),
                             clip.decode())

    @classmethod
    def from_keys(cls, name: str, duration: float, sample_rate: float,
                  keys: ClipKeys) -> DecodedClip:
        """A clip of decoded tracks (``Clip.decode()``, or keys made from another clip's)."""
        return cls(name, duration, sample_rate,
                   *(ChannelKeys.from_keys(keys, c)
                     for c in (TRANSLATION, ROTATION, SCALE, ALL_CHANNELS)))

    @property
    def channels(self) -> tuple[ChannelKeys, ChannelKeys, ChannelKeys]:
        """The channels in the order ``TRANSLATION, ROTATION, SCALE``."""
        return self.translation, self.rotation, self.scale

    @property
    def max_node(self) -> int:
        """The largest node index a track animates (-1 without tracks)."""
        return max((int(c.nodes.max()) for c in self.channels if len(c)), default=-1)
