"""Skin influences: the top ``count`` per vertex kept (renormalised) in the ``.snw``'s stored
width, and the vertex displacement that cut costs, at rest and over the clips."""

from __future__ import annotations

import numpy as np
from sinewy.core.assets import Skin
from sinewy.core.assets.layout import INFLUENCES
from sinewy.core.math import trs_compose, world_matrices
from sinewy.core.skinning import LinearBlendSkin

from .scene import RawScene, RawSkin

#: Most skin influences per vertex the converter keeps (``--influences``).
MAX_INFLUENCES = max(INFLUENCES)
#: float64 elements of gathered skinning matrices ``influence_error_mm`` holds at once (16 MB).
_PALETTE_BUDGET = 1 << 21


def stored_width(kept: int) -> int:
    """The ``.snw`` influence width (4 or 8) for a skin keeping ``kept`` influences per vertex."""
    return next(width for width in INFLUENCES if kept <= width)


def top_influences(skin: RawSkin, count: int) -> Skin:
    """Keep the ``count`` largest influences per vertex (renormalised), padded with zero weights
    to the stored width: 4, or 8 where more than 4 are kept (``count`` > 4 and the skin has
    vertices with more than 4 influences)."""
    used = int(np.count_nonzero(skin.weights, axis=1).max(initial=1))
    keep = min(count, used)
    weights = skin.weights[:, :keep].astype(np.float64)
    totals = weights.sum(axis=1, keepdims=True)
    weights = weights / np.where(totals > 0, totals, 1.0)
    width = stored_width(keep)
    joints = np.zeros((len(weights), width), dtype=np.uint16)
    padded = np.zeros((len(weights), width), dtype=np.float32)
    joints[:, :keep] = np.where(weights > 0, skin.joints[:, :keep], 0)
    padded[:, :keep] = weights
    return Skin(mesh=skin.mesh, joints=joints, weights=padded, bones=skin.bones,
                inverse_bind=skin.inverse_bind)


def influence_error_mm(raw: RawScene, skin: RawSkin, kept: Skin) -> dict[str, float]:
    """Largest vertex displacement (mm) that the influence cut costs, at rest and over clips."""
    cut = np.flatnonzero(np.count_nonzero(skin.weights, axis=1) > np.count_nonzero(
        kept.weights, axis=1))
    result = {"vertices_cut": len(cut), "rest_mm": 0.0, "clips_mm": 0.0}
    if not len(cut):
        return result
    positions = raw.meshes[skin.mesh].positions[cut]
    full_skin, top_skin = (LinearBlendSkin(each.joints[cut], each.weights[cut], positions,
                                           dtype=np.float64) for each in (skin, kept))
    nodes = raw.nodes
    poses = {"rest_mm": [(nodes.translation[None], nodes.rotation[None], nodes.scale[None])],
             "clips_mm": [(c.translation, c.rotation, c.scale) for c in raw.clips]}
    inverse_bind = skin.inverse_bind.astype(np.float64)
    # Frames a part at a time: the gathered palette of a part is F x cut x M matrices.
    part = max(1, _PALETTE_BUDGET // (len(cut) * skin.weights.shape[1] * 16))
    for name, frames in poses.items():
        for t, r, s in frames:
            for first in range(0, len(t), part):
                parts = slice(first, first + part)
                world = world_matrices(trs_compose(t[parts], r[parts], s[parts]).astype(np.float64),
                                       nodes.parents, nodes.levels)
                palette = world[:, skin.bones] @ inverse_bind
                full, top = full_skin.skin(palette), top_skin.skin(palette)
                gap = float(np.linalg.norm(full - top, axis=-1).max()) * 1000.0
                result[name] = max(result[name], gap)
    return result
