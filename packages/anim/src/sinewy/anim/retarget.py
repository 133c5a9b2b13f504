"""Clips across skeletons: a clip is bound to node indices, so playing it on another hierarchy
goes through ``retarget``, which matches nodes by name (with a name map for other rigs) and
compensates for the rest poses, and refuses a mismatch by naming it.

A rotation keeps its change from the rest pose in the bone's frame (``q' = R'_rest
R_rest^-1 q``), a translation its offset from the rest scaled by the ratio of the bones' rest
lengths, a scale its ratio to the rest. Retargeting A to B and back gives A's clip again.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from sinewy.core.assets import ROTATION, SCALE, TRANSLATION, Clip, Nodes
from sinewy.core.assets.clipcodec import ClipKeys
from sinewy.core.math import quat_conj, quat_mul, quat_normalize
from sinewy.core.tracks import DecodedClip

from .clips import AnimError, decoded


def node_map(source: Nodes, target: Nodes, names: Mapping[str, str] | None = None,
             used: np.ndarray | None = None, *, what: str = "clip") -> np.ndarray:
    """For each source node, its target node (-1: none); ``AnimError`` naming the ``used``
    source nodes that have no match."""
    names = dict(names or {})
    index = {name: i for i, name in enumerate(target.names)}
    mapped = np.array([index.get(names.get(n, n), -1) for n in source.names], np.intp)
    used = np.arange(len(source.names)) if used is None else np.unique(used)
    missing = [source.names[i] for i in used if mapped[i] < 0]
    if missing:
        shown = ", ".join(repr(n) for n in missing[:6]) + (", ..." if len(missing) > 6 else "")
        raise AnimError(f"{what}: {len(missing)} animated node(s) {shown} have no node of that "
                        "name in the target skeleton: give a name map (source name: target "
                        "name)")
    return mapped


def retarget(clip: Clip | DecodedClip, source: Nodes, target: Nodes,
             names: Mapping[str, str] | None = None) -> DecodedClip:
    """``clip`` (made for ``source``) as a clip for ``target`` (see the module)."""
    keys = clip if isinstance(clip, DecodedClip) else decoded(clip)
    tracks = keys.tracks  # every track, 4 wide, by channel
    mapped = node_map(source, target, names, tracks.nodes, what=f"retarget {keys.name!r}")
    rows = np.repeat(np.arange(len(tracks)), tracks.end - tracks.start)
    channel = tracks.track_channel[rows]
    src, dst = tracks.nodes[rows], mapped[tracks.nodes][rows]
    values = tracks.values.astype(np.float64)
    t, r, s = (channel == c for c in (TRANSLATION, ROTATION, SCALE))
    s_rest = np.asarray(source.translation, np.float64)[src[t]]
    t_rest = np.asarray(target.translation, np.float64)[dst[t]]
    s_len = np.linalg.norm(s_rest, axis=1)
    ratio = np.where(s_len > 1e-9, np.linalg.norm(t_rest, axis=1) / np.maximum(s_len, 1e-9), 1.0)
    values[t, :3] = t_rest + (values[t, :3] - s_rest) * ratio[:, None]
    s_rot = np.asarray(source.rotation, np.float64)[src[r]]
    t_rot = np.asarray(target.rotation, np.float64)[dst[r]]
    values[r] = quat_normalize(quat_mul(quat_mul(t_rot, quat_conj(s_rot)), values[r]))
    s_scale = np.asarray(source.scale, np.float64)[src[s]]
    t_scale = np.asarray(target.scale, np.float64)[dst[s]]
    values[s, :3] *= t_scale / np.where(np.abs(s_scale) > 1e-9, s_scale, 1.0)
    offsets = np.append(tracks.start, tracks.end[-1:] if len(tracks) else 0)
    moved = ClipKeys(node=mapped[tracks.nodes], channel=tracks.track_channel,
                     key_offset=offsets, frames=tracks.frames, values=values.astype(np.float32))
    return DecodedClip.from_keys(keys.name, keys.duration, keys.sample_rate, moved)
