"""Clip sampling: every track of a clip at time ``t`` at once, into a local-TRS ``Pose``.

A clip is decoded once per process (``sinewy.anim.clips.decoded``, through
``sinewy.core.tracks``, the kernel the converter measures its error with): quantised keys are
dequantised to float32 and the tracks of each channel packed into flat arrays, shared by every
player. Sampling is vectorised over all tracks of a channel: a per-track cursor (the segment of
the last sample) moves forward a key at a time for forward playback and falls back to one batched
binary search after a seek. ``ClipSampler`` samples one pose; ``PoseBatch`` many at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sinewy.core.assets import Clip, Nodes
from sinewy.core.math import lerp, slerp
from sinewy.core.tracks import DecodedClip

from .clips import decoded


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


class ClipSampler:
    """A clip bound for playback: ``sample(time, pose)`` writes the animated channels into a pose.

    ``time`` is in seconds from the start of the clip (the start of its FBX stack). Channels
    without a track are left as they are in ``pose`` (start from ``Pose.rest``). The decoded
    keys (``sinewy.core.tracks.DecodedClip``) are shared; the sampler keeps only its cursors."""

    def __init__(self, clip: Clip, node_count: int) -> None:
        self.decoded: DecodedClip = decoded(clip)
        if self.decoded.max_node >= node_count:
            raise ValueError(f"clip {clip.name!r}: track node {self.decoded.max_node} "
                             f"out of range (the hierarchy has {node_count} nodes)")
        self.clip = clip
        self._cursors = [keys.seek(0.0) for keys in self.decoded.channels]
        self._last_frame = -np.inf

    @property
    def duration(self) -> float:
        """The bound clip's duration (s)."""
        return self.decoded.duration

    def sample(self, time: float, pose: Pose) -> Pose:
        """The clip at ``time`` seconds into ``pose`` (in place); returns ``pose``."""
        frame = float(time) * self.decoded.sample_rate
        forward = frame >= self._last_frame
        for channel, keys in enumerate(self.decoded.channels):
            if not len(keys):
                continue
            cursor = self._cursors[channel]
            cursor = keys.advance(cursor, frame) if forward else keys.seek(frame)
            self._cursors[channel] = cursor
            pose.channel(channel)[keys.nodes] = keys.sample(cursor, frame)
        self._last_frame = frame
        return pose


def blend_poses(a: Pose, b: Pose, weight: float | np.ndarray, out: Pose) -> Pose:
    """Crossfade: ``out = a`` blended towards ``b`` by ``weight`` (0..1, one value or one per
    node; lerp T/S, slerp R). ``out`` may be ``a`` or ``b``."""
    w = np.asarray(weight, dtype=np.float32)
    out.translation[:] = lerp(a.translation, b.translation, w)
    out.rotation[:] = slerp(a.rotation, b.rotation, w)
    out.scale[:] = lerp(a.scale, b.scale, w)
    return out
