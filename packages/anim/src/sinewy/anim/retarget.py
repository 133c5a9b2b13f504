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
from sinewy.core.assets import ROTATION, SCALE, TRANSLATION, Clip, Nodes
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
    packed = clip if isinstance(clip, DecodedClip) else decoded(clip)
    keys = packed.keys()
    mapped = node_map(source, target, names, keys.node, what=f"retarget {packed.name!r}")
    rows = np.repeat(np.arange(len(keys.node)), np.diff(keys.key_offset))
    channel, src, dst = keys.channel[rows], keys.node[rows], mapped[keys.node][rows]
    values = keys.values.astype(np.float64)

    def rest(name: str) -> tuple[np.ndarray, np.ndarray]:
        return (np.asarray(getattr(source, name), np.float64)[src],
                np.asarray(getattr(target, name), np.float64)[dst])

    out = values.copy()
    moving = channel == TRANSLATION
    s_rest, t_rest = (r[moving] for r in rest("translation"))
    s_len = np.linalg.norm(s_rest, axis=1)
    ratio = np.where(s_len > 1e-9, np.linalg.norm(t_rest, axis=1) / np.maximum(s_len, 1e-9), 1.0)
    out[moving, :3] = t_rest + (values[moving, :3] - s_rest) * ratio[:, None]
    turning = channel == ROTATION
    s_rot, t_rot = (r[turning] for r in rest("rotation"))
    out[turning] = quat_normalize(quat_mul(quat_mul(t_rot, quat_conj(s_rot)), values[turning]))
    scaling = channel == SCALE
    s_scale, t_scale = (r[scaling] for r in rest("scale"))
    out[scaling, :3] = values[scaling, :3] * (
        t_scale / np.where(np.abs(s_scale) > 1e-9, s_scale, 1.0))
    moved = replace(keys, node=mapped[keys.node], values=out.astype(np.float32))
    return DecodedClip.from_keys(packed.name, packed.duration, packed.sample_rate, moved)
