"""CPU skinning of an asset's meshes (the numpy path: the reference, and the fallback without a
GL 4.3 context), on the core kernel ``sinewy.core.skinning``.

Every mesh is skinned alike: a skinned mesh over its skin's bones and inverse binds, an
unskinned one as a one-bone skin of its own node with ``geometry_to_node`` as the inverse bind
(so it follows its node, animated or not). ``MeshSkinner`` binds an asset once and writes
positions and normals into the arrays it is given, so a frame allocates nothing.
"""

from __future__ import annotations

import numpy as np
from sinewy.core.assets import Asset, Skin
from sinewy.core.skinning import LinearBlendSkin, skinning_matrices


def mesh_bones(asset: Asset, index: int) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                  np.ndarray]:
    """``(bones, inverse_bind, joints, weights)`` of mesh ``index``: its skin's, or one bone (its
    node, inverse bind ``geometry_to_node``) with every weight on it."""
    mesh = asset.meshes[index]
    skin = next((s for s in asset.skins if s.mesh == index), None)
    if skin is not None:
        return (np.asarray(skin.bones), np.asarray(skin.inverse_bind), np.asarray(skin.joints),
                np.asarray(skin.weights))
    count = mesh.vertex_count
    return (np.array([mesh.node], np.int32), np.asarray(mesh.geometry_to_node)[None],
            np.zeros((count, 1), np.uint16), np.ones((count, 1), np.float32))


class MeshSkinner:
    """Every mesh of ``asset`` bound for CPU skinning. ``skin(world, positions, normals)``
    writes each mesh's skinned positions and unit normals ``(..., V, 3)`` (leading axes: one
    per character, say) into the given arrays; ``outputs(batch)`` makes such arrays."""

    def __init__(self, asset: Asset) -> None:
        self.asset = asset
        self.kernels = []
        for index, mesh in enumerate(asset.meshes):
            bones, inverse_bind, joints, weights = mesh_bones(asset, index)
            self.kernels.append(LinearBlendSkin(joints, weights, mesh.positions, mesh.normals,
                                                bones=bones, inverse_bind=inverse_bind))

    def outputs(self, batch: tuple[int, ...] = ()) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Position and normal arrays ``(*batch, V, 3)`` float32 for every mesh."""
        shapes = [(*batch, kernel.vertex_count, 3) for kernel in self.kernels]
        return ([np.empty(s, np.float32) for s in shapes],
                [np.empty(s, np.float32) for s in shapes])

    def skin(self, world: np.ndarray, positions: list[np.ndarray],
             normals: list[np.ndarray] | None = None) -> list[np.ndarray]:
        """Skin every mesh for ``world`` ``(..., N, 4, 4)`` into ``positions`` (and
        ``normals``); returns ``positions``."""
        for index, kernel in enumerate(self.kernels):
            kernel.skin_world(world, out=positions[index],
                              normals_out=None if normals is None else normals[index])
        return positions


def skin_palette(world: np.ndarray, skin: Skin) -> np.ndarray:
    """Skinning matrices ``(K, 4, 4)``: each bone's world matrix times its inverse bind."""
    return skinning_matrices(world, np.asarray(skin.bones, dtype=np.intp), skin.inverse_bind)


def skin_positions(palette: np.ndarray, skin: Skin, positions: np.ndarray) -> np.ndarray:
    """Positions ``(V, 3)`` in mesh geometry space -> model space, blended over the skin's
    influences (``joints``/``weights`` ``(V, 4)`` or ``(V, 8)``)."""
    return LinearBlendSkin(skin.joints, skin.weights, positions).skin(palette)


def mesh_positions(asset: Asset, world: np.ndarray) -> list[np.ndarray]:
    """Model-space positions ``(V, 3)`` float32 of every mesh of ``asset`` for ``world``."""
    skinner = MeshSkinner(asset)
    positions, _ = skinner.outputs()
    return skinner.skin(np.asarray(world, dtype=np.float32), positions)
