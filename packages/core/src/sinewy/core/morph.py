"""Blend shapes (morph targets): the one definition of how channel weights move vertices, for
the CPU path, the tools and (in GLSL, the same formulas) the GPU mixer.

A channel with shapes at full weights ``w_1 < ... < w_k`` (in-between shapes at weights other
than 1; negative ones allowed) and the base shape at weight 0 blends piecewise linearly: a
channel weight ``x`` between two neighbouring points of ``{0, w_1, ..., w_k}`` mixes their two
shapes by ``x``'s position between them, and past the outer points the outer segments go on
(so weight 2 on a single shape at 1 doubles its deltas, weight -1 negates them). This is what
Maya shows and what ufbx computes (``ufbx_blend_keyframe.effective_weight``). Morphs apply in
mesh geometry space, before skinning.
"""

from __future__ import annotations

import itertools

import numpy as np

from .assets.model import Asset, Clip, MorphTargets


def shape_weights(targets: MorphTargets, weights: np.ndarray,
                  out: np.ndarray | None = None) -> np.ndarray:
    """The effective weight ``(S,)`` float32 of every shape for channel weights ``(C,)``."""
    first, count = targets.channel_shapes[:, 0].astype(np.intp), \
        targets.channel_shapes[:, 1].astype(np.intp)
    out = np.zeros(len(targets.shape_weights), np.float32) if out is None else out
    out[:] = 0.0
    if not len(first):
        return out
    # Points per channel: its shapes' full weights and 0 (the base shape, index -1), sorted;
    # rows padded with +inf past their last point.
    width = int(count.max()) + 1
    points = np.full((len(first), width), np.inf)
    owner = np.full((len(first), width), -1, np.intp)
    column = np.arange(width - 1)
    has = column < count[:, None]
    shape = np.where(has, first[:, None] + column, 0)
    points[:, :-1] = np.where(has, targets.shape_weights[shape], np.inf)
    owner[:, :-1] = np.where(has, shape, -1)
    points[np.arange(len(first)), count] = 0.0
    order = np.argsort(points, axis=1, kind="stable")
    points = np.take_along_axis(points, order, axis=1)
    owner = np.take_along_axis(owner, order, axis=1)
    x = np.asarray(weights, np.float64)
    rows = np.arange(len(first))
    segment = np.clip((points <= x[:, None]).sum(axis=1) - 1, 0, count - 1)
    low, high = points[rows, segment], points[rows, segment + 1]
    t = (x - low) / (high - low)
    for ends, share in ((owner[rows, segment], 1.0 - t), (owner[rows, segment + 1], t)):
        shaped = ends >= 0
        np.add.at(out, ends[shaped], share[shaped].astype(np.float32))
    return out


def apply_morphs(positions: np.ndarray, normals: np.ndarray | None, targets: MorphTargets,
                 weights: np.ndarray,
                 out: tuple[np.ndarray, np.ndarray | None] | None = None
                 ) -> tuple[np.ndarray, np.ndarray | None]:
    """Positions ``(V, 3)`` and normals ``(V, 3)`` (or ``None``) of a mesh with its blend
    channels at ``weights`` ``(C,)``: ``p + sum_s e_s * dp_s`` and ``normalize(n + sum_s e_s *
    dn_s)`` over the shapes' effective weights ``e_s`` (``shape_weights``). Writes into
    ``out`` (two arrays like the inputs) when given; returns the pair."""
    if out is None:
        out = (np.empty_like(positions), None if normals is None else np.empty_like(normals))
    moved, turned = out
    moved[:] = positions
    if turned is not None:
        turned[:] = normals
    effective = shape_weights(targets, weights)
    active = np.flatnonzero(effective)
    if not len(active):
        return out
    ranges = targets.shape_ranges[active].astype(np.intp)
    picks = np.concatenate([np.arange(a, a + n) for a, n in ranges])
    scale = np.repeat(effective[active], ranges[:, 1])[:, None]
    vertices = targets.vertices[picks].astype(np.intp)
    np.add.at(moved, vertices, scale * targets.position_deltas[picks])
    if turned is not None:
        np.add.at(turned, vertices, scale * targets.normal_deltas[picks])
        touched = np.unique(vertices)
        length = np.linalg.norm(turned[touched], axis=1, keepdims=True)
        turned[touched] /= np.where(length > 0, length, 1.0)
    return out


def rest_weights(asset: Asset) -> np.ndarray:
    """The un-animated scene's weight ``(C,)`` float32 of every blend channel of the asset
    (channels numbered over all meshes, mesh 0's first)."""
    parts = [m.morph_targets.channel_weights for m in asset.meshes if m.morph_targets]
    return np.concatenate([np.zeros(0, np.float32), *parts]).astype(np.float32)


def sample_weights(clip: Clip, time: float, out: np.ndarray) -> np.ndarray:
    """Write the weights of the channels ``clip`` animates at ``time`` s into ``out`` (the
    asset's channel weights, others left as they are: start from ``rest_weights``). Between
    keys the weight is linear; before the first key and after the last it holds."""
    frame = time * clip.sample_rate
    offsets = clip.weight_key_offset.tolist()
    for track, channel in enumerate(clip.weight_channel.tolist()):
        keys = slice(offsets[track], offsets[track + 1])
        out[channel] = np.interp(frame, clip.weight_key_frames[keys].astype(np.float64),
                                 clip.weight_values[keys])
    return out


def channel_ranges(asset: Asset) -> list[slice]:
    """Each mesh's blend channels in the asset's channel numbering (``weights[ranges[m]]`` are
    mesh ``m``'s)."""
    return [slice(a, b) for a, b in itertools.pairwise(asset.blend_channel_offsets())]
