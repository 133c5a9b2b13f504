"""Pose kernels over many characters at once: weighted blends, additive deltas, masked layers.

A ``Poses`` holds the local TRS of ``M`` characters of one skeleton: translation ``(M, N, 3)``,
rotation ``(M, N, 4)`` xyzw and scale ``(M, N, 3)``. Blending is a weighted sum with the
rotations brought into the first input's hemisphere and normalised (nlerp: within 1e-3 rad of
slerp for inputs up to 30 degrees apart, and the same at 0 and 1). An additive pose is a delta
against a reference, as three.js's ``makeClipAdditive``: translation and scale subtract, a
rotation is ``conj(reference) * q``; adding applies ``base * delta^weight``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from sinewy.core.math import quat_conj, quat_mul, quat_normalize, slerp

from .clips import AnimError

_IDENTITY = np.float32([0, 0, 0, 1])


@dataclass
class Poses:
    """Local TRS of ``M`` characters of ``N`` nodes each (float32 arrays, see the module)."""

    translation: np.ndarray
    rotation: np.ndarray
    scale: np.ndarray

    @classmethod
    def broadcast(cls, translation: np.ndarray, rotation: np.ndarray, scale: np.ndarray,
                  count: int) -> Poses:
        """``count`` writable copies of one pose ``(N, .)``."""
        return cls(*(np.repeat(np.asarray(a, np.float32)[None], count, axis=0)
                     for a in (translation, rotation, scale)))

    @property
    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.translation, self.rotation, self.scale


def blend(poses: Sequence[Poses], weights: np.ndarray) -> Poses:
    """The weighted blend of ``poses`` by ``weights`` ``(M, k)`` (or ``(M, N, k)`` per node),
    normalised per character (a row of zeros gives the first input)."""
    w = normalised(np.asarray(weights, np.float32))
    out = Poses(*(np.zeros_like(a) for a in poses[0].arrays))
    rows = np.arange(len(w))
    for i, pose in enumerate(poses):
        blend_into(out, rows, pose, w[..., i])
    return finish(out)


def normalised(weights: np.ndarray) -> np.ndarray:
    """``weights`` ``(M, k)`` or ``(M, N, k)`` scaled to sum to 1 over the last axis (a row of
    zeros becomes the first input alone)."""
    total = weights.sum(axis=-1, keepdims=True)
    first = np.eye(weights.shape[-1], dtype=weights.dtype)[0]
    return np.where(total > 0, weights / np.where(total > 0, total, 1), first)


def blend_into(out: Poses, rows: np.ndarray, pose: Poses, weight: np.ndarray) -> None:
    """Add ``weight`` ``(k,)`` or ``(k, N)`` times ``pose`` (``k`` characters) to rows ``rows``
    of the running sum ``out``; each rotation joins the hemisphere of the sum so far."""
    w = np.asarray(weight, np.float32)
    lane = (w[:, None] if w.ndim == 1 else w)[..., None]
    out.translation[rows] += lane * pose.translation
    out.scale[rows] += lane * pose.scale
    so_far = out.rotation[rows]
    sign = np.where(np.sum(pose.rotation * so_far, axis=-1, keepdims=True) < 0, -1, 1)
    out.rotation[rows] = so_far + (lane * sign) * pose.rotation


def finish(out: Poses) -> Poses:
    """The running sum of ``blend_into`` as a pose (rotations normalised), in place."""
    quat_normalize(out.rotation, out=out.rotation)
    return out


def crossfade(a: Poses, b: Poses, weight: np.ndarray) -> Poses:
    """``a`` towards ``b`` by ``weight`` ``(M,)`` or ``(M, N)`` (lerp T/S, slerp R)."""
    w = np.asarray(weight, np.float32)
    w = w[:, None] if w.ndim == 1 else w
    lane = w[..., None]
    return Poses(a.translation + (b.translation - a.translation) * lane,
                 slerp(a.rotation, b.rotation, np.broadcast_to(w, a.rotation.shape[:-1])),
                 a.scale + (b.scale - a.scale) * lane)


def make_additive(pose: Poses, reference: Poses) -> Poses:
    """``pose`` as a delta against ``reference`` (broadcasting; three.js makeClipAdditive)."""
    return Poses(pose.translation - reference.translation,
                 quat_mul(quat_conj(reference.rotation), pose.rotation),
                 pose.scale - reference.scale)


def add(base: Poses, delta: Poses, weight: np.ndarray) -> Poses:
    """``base`` with the additive ``delta`` applied by ``weight`` ``(M,)`` or ``(M, N)``."""
    w = np.asarray(weight, np.float32)
    w = w[:, None] if w.ndim == 1 else w
    lane = w[..., None]
    identity = np.broadcast_to(_IDENTITY, delta.rotation.shape)
    partial = slerp(identity, delta.rotation, np.broadcast_to(w, delta.rotation.shape[:-1]))
    return Poses(base.translation + delta.translation * lane,
                 quat_normalize(quat_mul(base.rotation, partial)),
                 base.scale + delta.scale * lane)


def subtree_mask(parents: np.ndarray, names: Sequence[str], include: Sequence[str],
                 exclude: Sequence[str] = (), weights: Sequence[tuple[str, float]] = (), *,
                 where: str = "mask") -> np.ndarray:
    """Per-node weights (float32 ``(N,)``): 1 on each ``include`` node and its subtree, 0 on
    each ``exclude`` node and its subtree (inside an included one), 0 elsewhere; then each
    ``(node, weight)`` of ``weights`` over that node's subtree, shallower nodes first."""
    index = {name: i for i, name in enumerate(names)}
    chosen = np.zeros(len(names), np.float32)
    steps = [(name, 1.0) for name in include] + [(name, 0.0) for name in exclude]
    missing = [name for name, _ in [*steps, *weights] if name not in index]
    if missing:
        raise AnimError(f"{where}: no node {missing[0]!r} in the skeleton")
    steps += sorted(weights, key=lambda item: index[item[0]])  # depth order: parents first
    for name, value in steps:
        inside = np.zeros(len(names), bool)
        inside[index[name]] = True
        for i in range(index[name] + 1, len(names)):  # depth order: parents come first
            inside[i] = parents[i] >= 0 and inside[parents[i]]
        chosen[inside] = value
    return chosen
