"""Clips across skeletons: a clip is bound to node indices, so playing it on another hierarchy
goes through ``retarget``, which matches nodes by name (with a name map for other rigs) and
compensates for the rest poses, and refuses a mismatch by naming it.

A rotation keeps its change from the rest pose in the bone's frame (``q' = R'_rest
R_rest^-1 q``), a translation its offset from the rest scaled by the ratio of the bones' rest
lengths, a scale its ratio to the rest. Retargeting A to B and back gives A's clip again.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np
from sinewy.core.assets import Clip, Nodes
from sinewy.core.math import quat_conj, quat_mul, quat_normalize
from sinewy.core.tracks import ChannelKeys, DecodedClip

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
    used = np.concatenate([c.nodes for c in keys.channels])
    mapped = node_map(source, target, names, used, what=f"retarget {keys.name!r}")
    t_channel, r_channel, s_channel = keys.channels

    def moved(channel: ChannelKeys, values: np.ndarray) -> ChannelKeys:
        out = replace(channel, nodes=mapped[channel.nodes], values=values.astype(np.float32))
        for array in (out.nodes, out.values):
            array.flags.writeable = False
        return out

    def per_key(channel: ChannelKeys, rest: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rows = np.repeat(np.arange(len(channel)), channel.end - channel.start)
        src, dst = channel.nodes[rows], mapped[channel.nodes][rows]
        return np.asarray(rest[0], np.float64)[src], np.asarray(rest[1], np.float64)[dst]

    s_rest, t_rest = per_key(t_channel, (source.translation, target.translation))
    s_len = np.linalg.norm(s_rest, axis=1)
    ratio = np.where(s_len > 1e-9, np.linalg.norm(t_rest, axis=1) / np.maximum(s_len, 1e-9), 1.0)
    translation = t_rest + (t_channel.values - s_rest) * ratio[:, None]
    s_rot, t_rot = per_key(r_channel, (source.rotation, target.rotation))
    rotation = quat_normalize(quat_mul(quat_mul(t_rot, quat_conj(s_rot)), r_channel.values))
    s_scale, t_scale = per_key(s_channel, (source.scale, target.scale))
    scale = s_channel.values * (t_scale / np.where(np.abs(s_scale) > 1e-9, s_scale, 1.0))
    return DecodedClip(keys.name, keys.duration, keys.sample_rate,
                       moved(t_channel, translation), moved(r_channel, rotation),
                       moved(s_channel, scale))
