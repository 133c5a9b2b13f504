"""Clip tracks decoded for sampling, and the one key-interpolation kernel.

The converter (key reduction and its error checks) and the runtime (``sinewy.anim``) both sample
tracks through these functions, so the error the converter measures is the error the runtime
shows. Between keys, translation and scale lerp and rotation slerps along the shorter arc
(``sinewy.core.math``); before the first key and after the last the value holds.

``DecodedClip.from_clip`` decodes a stored clip once (dequantising keys) into one immutable
``ChannelKeys`` per channel, which any number of players share; a player keeps only its cursor
(the segment each track sampled last), as ozz-animation splits ``Animation`` from its sampling
context.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sinewy.core.assets import ROTATION, SCALE, TRANSLATION, Clip
from sinewy.core.assets.clipcodec import ClipKeys
from sinewy.core.math import lerp, slerp

#: Value width of each channel's keys.
CHANNEL_WIDTH = {TRANSLATION: 3, ROTATION: 4, SCALE: 3}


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

    Track ``k`` animates node ``nodes[k]``; its keys are rows ``start[k]:end[k]`` of ``frames``
    (float64 key frame numbers) and ``values`` (float32 ``(keys, width)``). A cursor is an intp
    array with, per track, the row of the key that starts the segment being sampled.
    """

    channel: int
    nodes: np.ndarray
    start: np.ndarray
    end: np.ndarray
    frames: np.ndarray
    values: np.ndarray
    packed: np.ndarray  # frames shifted by track so that they increase over the whole array
    shift: np.ndarray  # each track's shift of ``packed``
    last_segment: np.ndarray  # the last row a cursor may hold (the first key of a one-key track)

    @classmethod
    def from_clip(cls, clip: Clip, channel: int) -> ChannelKeys:
        """Decode the tracks of ``channel`` of ``clip`` (dequantised to float32)."""
        return cls.from_keys(clip.decode(), channel)

    @classmethod
    def from_keys(cls, keys: ClipKeys, channel: int) -> ChannelKeys:
        """The tracks of ``channel`` of a decoded clip (``Clip.decode()``)."""
        tracks = np.flatnonzero(keys.channel == channel)
        counts = (keys.key_offset[tracks + 1] - keys.key_offset[tracks]).astype(np.intp)
        rows = np.repeat(keys.key_offset[tracks] - np.cumsum(counts) + counts, counts) + \
            np.arange(counts.sum())
        start = (np.cumsum(counts) - counts).astype(np.intp)
        flat = keys.frames[rows].astype(np.float64)
        stride = (flat.max() + 2.0) if len(flat) else 1.0
        shift = np.arange(len(tracks)) * stride
        arrays = dict(
            nodes=keys.node[tracks].astype(np.intp), start=start, end=start + counts,
            frames=flat, values=np.ascontiguousarray(keys.values[rows, :CHANNEL_WIDTH[channel]]),
            packed=flat + np.repeat(shift, counts), shift=shift,
            last_segment=np.maximum(start + counts - 2, start))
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
        """A new cursor onto the segment holding ``frame`` (a scalar, or one frame per track)."""
        found = np.searchsorted(self.packed, frame + self.shift, side="right") - 1
        return np.clip(found, self.start, self.last_segment)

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
        """Every track's value at ``frame`` from the segments of ``cursor``: ``(tracks, width)``
        (into ``out`` when given)."""
        i1 = np.minimum(cursor + 1, self.end - 1)
        return interpolate_keys(self.frames, self.values, cursor, i1, frame,
                                rotation=self.rotation, out=out)


@dataclass(frozen=True, eq=False)
class DecodedClip:
    """A clip decoded once for sampling: its timing and one ``ChannelKeys`` per channel."""

    name: str
    duration: float
    sample_rate: float
    translation: ChannelKeys
    rotation: ChannelKeys
    scale: ChannelKeys

    @classmethod
    def from_clip(cls, clip: Clip) -> DecodedClip:
        """Decode every track of ``clip`` (the whole clip at once: ``Clip.decode()``)."""
        keys = clip.decode()
        return cls(clip.name, float(clip.duration), float(clip.sample_rate),
                   *(ChannelKeys.from_keys(keys, c) for c in (TRANSLATION, ROTATION, SCALE)))

    @property
    def channels(self) -> tuple[ChannelKeys, ChannelKeys, ChannelKeys]:
        """The channels in the order ``TRANSLATION, ROTATION, SCALE``."""
        return self.translation, self.rotation, self.scale

    @property
    def max_node(self) -> int:
        """The largest node index a track animates (-1 without tracks)."""
        return max((int(c.nodes.max()) for c in self.channels if len(c)), default=-1)
