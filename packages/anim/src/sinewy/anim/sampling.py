"""Clip sampling: every track of a clip at time ``t`` at once, into a local-TRS ``Pose``.

Binding a clip (``ClipSampler(clip, node_count)``) decodes it once: quantised keys are
dequantised to float32 and the tracks of each channel are packed into flat arrays. Sampling is
then vectorised over all tracks of a channel: a cached per-track cursor (the segment of the last
sample) moves forward a key at a time for forward playback and falls back to one batched binary
search after a seek; translation and scale lerp, rotation slerps (shortest path); before the
first key and after the last the value holds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sinewy.core.assets import ROTATION, SCALE, TRANSLATION, Clip, Nodes
from sinewy.core.math import lerp, slerp

# A forward step moves a cursor this many keys at most before a full search is cheaper.
_FORWARD_STEPS = 4


@dataclass
class Pose:
    """Local translation ``(N, 3)``, rotation ``(N, 4)`` xyzw and scale ``(N, 3)`` of every node."""

    translation: np.ndarray
    rotation: np.ndarray
    scale: np.ndarray

    @classmethod
    def rest(cls, nodes: Nodes) -> Pose:
        """A new pose holding the nodes' rest (un-animated) local TRS."""
        return cls(np.array(nodes.translation, dtype=np.float32),
                   np.array(nodes.rotation, dtype=np.float32),
                   np.array(nodes.scale, dtype=np.float32))

    def copy_from(self, other: Pose) -> None:
        """Overwrite this pose with ``other`` (same node count), in place."""
        self.translation[:] = other.translation
        self.rotation[:] = other.rotation
        self.scale[:] = other.scale

    def channel(self, channel: int) -> np.ndarray:
        """The array of one channel (``TRANSLATION``, ``ROTATION`` or ``SCALE``)."""
        return (self.translation, self.rotation, self.scale)[channel]


class _ChannelTracks:
    """The decoded tracks of one channel, packed: keys of track ``k`` at ``start[k]:end[k]``."""

    def __init__(self, clip: Clip, tracks: np.ndarray, width: int) -> None:
        self.nodes = clip.track_node[tracks].astype(np.intp)
        frames, values = [], []
        for k in tracks:
            f, v = clip.decode_track(int(k))
            frames.append(f.astype(np.float64))
            values.append(v)
        counts = np.array([len(f) for f in frames], dtype=np.intp)
        self.start = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.intp)
        self.end = self.start + counts
        self.frames = np.concatenate(frames) if frames else np.zeros(0)
        self.values = (np.concatenate(values).astype(np.float32) if values
                       else np.zeros((0, width), np.float32))
        # Keys made globally increasing (track k shifted by k * stride) for one batched search.
        stride = (self.frames.max() + 2.0) if len(self.frames) else 1.0
        self._shift = np.arange(len(tracks)) * stride
        self._packed = self.frames + np.repeat(self._shift, counts)
        self._last_segment = np.maximum(self.end - 2, self.start)  # a one-key track stays at 0
        self.cursor = self.start.copy()
        self.rotation = width == 4

    def seek(self, frame: float) -> None:
        """Cursor of every track onto the segment holding ``frame`` (batched binary search)."""
        found = np.searchsorted(self._packed, frame + self._shift, side="right") - 1
        self.cursor = np.clip(found, self.start, self._last_segment)

    def advance(self, frame: float) -> None:
        """Move cursors forward to ``frame`` a key at a time (seek when that would take long)."""
        if not len(self.nodes):
            return
        for _ in range(_FORWARD_STEPS):
            nxt = self.cursor + 1
            move = (nxt <= self._last_segment) & (self.frames[np.minimum(nxt, len(self.frames) - 1)]
                                                  <= frame)
            if not move.any():
                return
            self.cursor = np.where(move, nxt, self.cursor)
        self.seek(frame)

    def sample(self, frame: float, out: np.ndarray) -> None:
        """Write every track's value at ``frame`` (samples) into rows ``nodes`` of ``out``."""
        if not len(self.nodes):
            return
        i0 = self.cursor
        i1 = np.minimum(i0 + 1, self.end - 1)
        f0, f1 = self.frames[i0], self.frames[i1]
        span = np.where(f1 > f0, f1 - f0, 1.0)
        t = np.clip((frame - f0) / span, 0.0, 1.0).astype(np.float32)
        v0, v1 = self.values[i0], self.values[i1]
        out[self.nodes] = slerp(v0, v1, t) if self.rotation else lerp(v0, v1, t)


class ClipSampler:
    """A clip bound for playback: ``sample(time, pose)`` writes the animated channels into a pose.

    ``time`` is in seconds from the start of the clip (the start of its FBX stack). Channels
    without a track are left as they are in ``pose`` (start from ``Pose.rest``)."""

    def __init__(self, clip: Clip, node_count: int) -> None:
        if clip.track_count and int(np.max(clip.track_node)) >= node_count:
            raise ValueError(f"clip {clip.name!r}: track node {int(np.max(clip.track_node))} "
                             f"out of range (the hierarchy has {node_count} nodes)")
        self.clip = clip
        channel = np.asarray(clip.track_channel)
        self._channels = {c: _ChannelTracks(clip, np.flatnonzero(channel == c), width)
                          for c, width in ((TRANSLATION, 3), (ROTATION, 4), (SCALE, 3))}
        self._last_frame = -np.inf

    @property
    def duration(self) -> float:
        """The bound clip's duration (s)."""
        return float(self.clip.duration)

    def sample(self, time: float, pose: Pose) -> Pose:
        """The clip at ``time`` seconds into ``pose`` (in place); returns ``pose``."""
        frame = float(time) * float(self.clip.sample_rate)
        forward = frame >= self._last_frame
        for channel, tracks in self._channels.items():
            if forward:
                tracks.advance(frame)
            else:
                tracks.seek(frame)
            tracks.sample(frame, pose.channel(channel))
        self._last_frame = frame
        return pose


def blend_poses(a: Pose, b: Pose, weight: float, out: Pose) -> Pose:
    """Crossfade: ``out = a`` blended towards ``b`` by ``weight`` (0..1; lerp T/S, slerp R)."""
    w = np.float32(weight)
    out.translation[:] = lerp(a.translation, b.translation, w)
    out.rotation[:] = slerp(a.rotation, b.rotation, np.full(len(a.rotation), w))
    out.scale[:] = lerp(a.scale, b.scale, w)
    return out
