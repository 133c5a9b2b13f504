"""Clips across skeletons: a clip is bound to node indices, so playing it on another hierarchy
goes through ``retarget``, which matches nodes by name (with a name map for other rigs) and
compensates for the rest poses, and refuses a mismatch by naming it.

With ``space="bone"`` (the default: rigs whose bones have the same axes) a rotation keeps its
change from the rest pose in the bone's frame (``q' = R'_rest R_rest^-1 q``) and a translation
its offset from the rest, scaled by the ratio of the bones' rest lengths. With ``space="model"``
(rigs in the same rest pose whose bones' axes differ, such as a Mixamo rig exported by Blender
and the same rig from FBX2glTF) the changes are kept in the model's axes: a rotation becomes
``A_parent q A_bone^-1`` with ``A = W'_rest^-1 W_rest`` of the model-space rest rotations, and
a translation's offset goes through each parent's rest frame (a Z-up rig in centimetres plays
on a Y-up one in metres), scaled by the ratio of the model-space rest lengths. A scale keeps its
ratio to the rest. Retargeting A to B and back gives A's clip again.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from sinewy.core.assets import ROTATION, SCALE, TRANSLATION, Clip, Nodes
from sinewy.core.assets.clipcodec import ClipKeys
from sinewy.core.math import (
    mat_to_quat,
    quat_conj,
    quat_mul,
    quat_normalize,
    trs_compose,
    world_matrices,
)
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


def rest_frames(nodes: Nodes) -> tuple[np.ndarray, np.ndarray]:
    """Each node's and its parent's model-space linear part at rest, ``(N, 3, 3)`` each (the
    identity above a root)."""
    local = trs_compose(*(np.asarray(a, np.float64) for a in
                          (nodes.translation, nodes.rotation, nodes.scale)))
    own = world_matrices(local, nodes.parents, nodes.levels)[:, :3, :3]
    parents = np.asarray(nodes.parents)
    return own, np.where((parents >= 0)[:, None, None], own[np.maximum(parents, 0)], np.eye(3))


def unit_rotations(linear: np.ndarray) -> np.ndarray:
    """The rotations ``(K, 4)`` of linear parts ``(K, 3, 3)`` with uniform scale."""
    unit = linear / np.cbrt(np.linalg.det(linear))[:, None, None]
    return mat_to_quat(unit.astype(np.float32)).astype(np.float64)


def retarget(clip: Clip | DecodedClip, source: Nodes, target: Nodes,
             names: Mapping[str, str] | None = None, *, space: str = "bone") -> DecodedClip:
    """``clip`` (made for ``source``) as a clip for ``target`` (see the module); ``space``
    ``"bone"`` keeps each change in the bone's frame, ``"model"`` in the model's axes."""
    if space not in ("bone", "model"):
        raise ValueError(f"retarget: space must be 'bone' or 'model', got {space!r}")
    keys = clip if isinstance(clip, DecodedClip) else decoded(clip)
    tracks = keys.tracks  # every track, 4 wide, by channel
    mapped = node_map(source, target, names, tracks.nodes, what=f"retarget {keys.name!r}")
    rows = np.repeat(np.arange(len(tracks)), tracks.end - tracks.start)
    channel = tracks.track_channel[rows]
    src, dst = tracks.nodes[rows], mapped[tracks.nodes][rows]
    values = tracks.values.astype(np.float64)
    t, r, s = (channel == c for c in (TRANSLATION, ROTATION, SCALE))
    (s_own, s_parent), (t_own, t_parent) = rest_frames(source), rest_frames(target)
    if space == "bone":
        s_parent = t_parent = np.repeat(np.eye(3)[None], max(len(s_own), len(t_own)), axis=0)
    s_rest = np.asarray(source.translation, np.float64)[src[t]]
    t_rest = np.asarray(target.translation, np.float64)[dst[t]]
    s_frame, t_frame = s_parent[src[t]], t_parent[dst[t]]
    s_len = np.linalg.norm(np.einsum("kij,kj->ki", s_frame, s_rest), axis=1)
    t_len = np.linalg.norm(np.einsum("kij,kj->ki", t_frame, t_rest), axis=1)
    ratio = np.where(s_len > 1e-12, t_len / np.maximum(s_len, 1e-12), 1.0)
    moved_by = np.einsum("kij,kj->ki", s_frame, values[t, :3] - s_rest) * ratio[:, None]
    values[t, :3] = t_rest + np.linalg.solve(t_frame, moved_by[..., None])[..., 0]
    q = values[r]
    if space == "bone":  # q' = R'_rest R_rest^-1 q
        s_rot = np.asarray(source.rotation, np.float64)[src[r]]
        t_rot = np.asarray(target.rotation, np.float64)[dst[r]]
        values[r] = quat_normalize(quat_mul(quat_mul(t_rot, quat_conj(s_rot)), q))
    else:  # the model-space change: q' = A_parent q A_bone^-1, A = W'_rest^-1 W_rest
        parent = quat_mul(quat_conj(unit_rotations(t_parent[dst[r]])),
                          unit_rotations(s_parent[src[r]]))
        own = quat_mul(quat_conj(unit_rotations(t_own[dst[r]])), unit_rotations(s_own[src[r]]))
        values[r] = quat_normalize(quat_mul(quat_mul(parent, q), quat_conj(own)))
    s_scale = np.asarray(source.scale, np.float64)[src[s]]
    t_scale = np.asarray(target.scale, np.float64)[dst[s]]
    values[s, :3] *= t_scale / np.where(np.abs(s_scale) > 1e-9, s_scale, 1.0)
    offsets = np.append(tracks.start, tracks.end[-1:] if len(tracks) else 0)
    moved = ClipKeys(node=mapped[tracks.nodes], channel=tracks.track_channel,
                     key_offset=offsets, frames=tracks.frames, values=values.astype(np.float32))
    return DecodedClip.from_keys(keys.name, keys.duration, keys.sample_rate, moved)
