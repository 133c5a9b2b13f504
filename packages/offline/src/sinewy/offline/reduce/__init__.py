"""Clip reduction: a dense baked ``RawClip`` to the compact tracks of a ``Clip``, within a
model-space error bound (docs/anim.md).

- ``measure``: the error measure (virtual vertices, as ACL) and the sensitivities of tracks;
- ``budget``: the bound split between tracks, and its refinement;
- ``keys``: which frames of a track to keep;
- ``fit``: the storage of each track (drop, hold, grid step, keys, difference order);
- ``build``: clips from fitted tracks, the lossless tracks, the report figures;
- ``reducer``: ``reduce_clip``, the rounds that tie them together.
"""

from sinewy.core.exports import exports

__getattr__, __dir__, __all__ = exports(__name__, {
    "measure": ["SHELL_DISTANCE_M"],
    "reducer": ["WORK_LIMIT", "check_work", "reduce_clip"],
})
