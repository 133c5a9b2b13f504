"""Clips from fitted tracks, the lossless tracks, and the figures of the conversion report."""

from __future__ import annotations

from typing import Any

import numpy as np
from sinewy.core.assets import ROTATION, SCALE, TRANSLATION, Clip, Nodes
from sinewy.core.assets.clipcodec import RAW, TrackData, encode_tracks, storage_layout
from sinewy.core.assets.quantise import FOUR
from sinewy.offline.scene import RawClip

from .measure import Channels


def build_clip(raw: RawClip, tracks: list[TrackData]) -> Clip:
    """The clip storing ``tracks`` (in node, then channel order) with the raw clip's timing."""
    tracks = sorted(tracks, key=lambda t: (t.node, t.channel))
    frames = raw.rotation.shape[0]
    records, widths, bits = encode_tracks(tracks, frames)
    return Clip(name=raw.name, duration=float(raw.duration), sample_rate=float(raw.sample_rate),
                source_fps=float(raw.source_fps), start_time=float(raw.start_time),
                frames=frames, tracks=records, widths=widths, bits=bits)


def rest_values(nodes: Nodes) -> Channels:
    """The rest pose's local T, R, S (float64)."""
    return tuple(np.asarray(a, dtype=np.float64)
                 for a in (nodes.translation, nodes.rotation, nodes.scale))


def lossless_tracks(channels: Channels, nodes: Nodes) -> list[TrackData]:
    """Every key of every animated channel as float32; a channel exactly constant is one key,
    one exactly at rest (rotations: or its negation) has no track."""
    frames = channels[ROTATION].shape[0]
    out = []
    for channel, (values, rest) in enumerate(zip(channels, rest_values(nodes), strict=True)):
        layout = FOUR if channel == ROTATION else 0
        at_rest = np.all(values == rest[None].astype(np.float32), axis=(0, 2))
        if channel == ROTATION:
            at_rest |= np.all(values == -rest[None].astype(np.float32), axis=(0, 2))
        constant = np.all(values == values[:1], axis=(0, 2))
        for node in np.flatnonzero(~at_rest):
            keys = np.zeros(1, np.int64) if constant[node] else np.arange(frames)
            out.append(TrackData(int(node), channel, layout, RAW, 0, keys,
                                 np.ascontiguousarray(values[keys, node])))
    return out


def clip_report(raw: RawClip, clip: Clip, nodes: Nodes, error: float,
                extra: dict[str, Any]) -> dict[str, Any]:
    """The figures of one reduced clip (``--report`` and the benchmarks)."""
    frames = raw.rotation.shape[0]
    n = len(nodes)
    layout = storage_layout(clip)
    moving = {(int(node), int(channel)) for node, channel, count in zip(
        clip.track_node, clip.track_channel, layout.counts, strict=True) if count > 1}
    rotation_only = sum(1 for i in range(n) if (i, ROTATION) in moving
                        and (i, TRANSLATION) not in moving and (i, SCALE) not in moving)
    return {
        "clip": raw.name,
        "frames": frames,
        "nodes": n,
        "tracks_in": 3 * n,
        "tracks_out": clip.track_count,
        "dropped": 3 * n - clip.track_count,
        "constant": int(np.count_nonzero(layout.counts == 1)),
        "rotation_only": rotation_only,
        "quantised": int(np.count_nonzero(layout.coding != RAW)),
        "keys_in": 3 * n * frames,
        "keys_out": int(layout.key_offset[-1]),
        "bytes_raw": frames * n * 10 * 4,
        "bytes_stored": clip.stored_bytes,
        "max_error_mm": error * 1000.0,
        **extra,
    }
