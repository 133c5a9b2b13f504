"""CPU skinning of an asset's meshes (the numpy path: the reference, and the fallback without a
GL 4.3 context), on the core kernels ``sinewy.core.morph`` and ``sinewy.core.skinning``.

Every mesh is skinned alike: a skinned mesh over its skin's bones and inverse binds, an
unskinned one as a one-bone skin of its own node with ``geometry_to_node`` as the inverse bind
(so it follows its node, animated or not). Blend shapes move the rest positions and normals
first (at the blend channel weights, the asset's numbering); a mesh with ``skin_to_node`` (a
Maya skin moved after binding) places the skinned result with ``world[node] @ skin_to_node``.
``MeshSkinner`` binds an asset once and writes positions and normals into the arrays it is
given, so a frame allocates nothing but the blend-shaped rest vertices.
"""

from __future__ import annotations

import numpy as np
from sinewy.core.assets import Asset, Mesh, Skin
from sinewy.core.morph import apply_morphs, channel_ranges, rest_weights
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


def mesh_place(asset: Asset, index: int) -> tuple[int, np.ndarray] | None:
    """``(node, skin_to_node)`` of a skinned mesh placed after skinning, else None."""
    mesh = asset.meshes[index]
    if mesh.skin_to_node is None or not any(s.mesh == index for s in asset.skins):
        return None
    return mesh.node, np.asarray(mesh.skin_to_node)


def morphed_rest(mesh: Mesh, weights: np.ndarray, order: np.ndarray | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
    """The rest positions and normals ``(..., V, 3)`` float32 of a blend-shaped ``mesh`` at its
    channel weights ``(..., C_mesh)`` (``sinewy.core.morph``), its vertices in ``order`` (stream
    position -> mesh vertex) when given."""
    weights = np.asarray(weights, np.float32)
    batch = weights.shape[:-1]
    count = mesh.vertex_count
    positions = np.empty((*batch, count, 3), np.float32)
    normals = np.empty((*batch, count, 3), np.float32)
    rest_positions = np.asarray(mesh.positions, np.float32)
    rest_normals = np.asarray(mesh.normals, np.float32)
    for at in np.ndindex(batch):
        apply_morphs(rest_positions, rest_normals, mesh.morph_targets, weights[at],
                     out=(positions[at], normals[at]))
    if order is None:
        return positions, normals
    return np.take(positions, order, axis=-2), np.take(normals, order, axis=-2)


class MeshSkinner:
    """Every mesh of ``asset`` bound for CPU skinning. ``skin(world, positions, normals,
    weights)`` writes each mesh's skinned positions and unit normals ``(..., V, 3)`` (leading
    axes: one per character, say) into the given arrays; ``outputs(batch)`` makes such arrays."""

    def __init__(self, asset: Asset) -> None:
        self.asset = asset
        self.rest_weights = rest_weights(asset)
        self.channels = channel_ranges(asset)
        self.kernels = []
        for index, mesh in enumerate(asset.meshes):
            bones, inverse_bind, joints, weights = mesh_bones(asset, index)
            self.kernels.append(LinearBlendSkin(joints, weights, mesh.positions, mesh.normals,
                                                bones=bones, inverse_bind=inverse_bind,
                                                place=mesh_place(asset, index)))

    def outputs(self, batch: tuple[int, ...] = ()) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Position and normal arrays ``(*batch, V, 3)`` float32 for every mesh."""
        shapes = [(*batch, kernel.vertex_count, 3) for kernel in self.kernels]
        return ([np.empty(s, np.float32) for s in shapes],
                [np.empty(s, np.float32) for s in shapes])

    def skin(self, world: np.ndarray, positions: list[np.ndarray],
             normals: list[np.ndarray] | None = None,
             weights: np.ndarray | None = None) -> list[np.ndarray]:
        """Skin every mesh for ``world`` ``(..., N, 4, 4)`` and blend channel weights ``(...,
        C)`` (default: the rest weights) into ``positions`` (and ``normals``); returns
        ``positions``."""
        world = np.asarray(world, np.float32)
        batch = world.shape[:-3]
        weights = self.rest_weights if weights is None else np.asarray(weights, np.float32)
        if weights.shape[-1:] != self.rest_weights.shape:
            raise ValueError(f"MeshSkinner.skin: weights {weights.shape}: expected (..., "
                             f"{len(self.rest_weights)}) blend channel weights")
        weights = np.broadcast_to(weights, (*batch, len(self.rest_weights)))
        for index, kernel in enumerate(self.kernels):
            mesh = self.asset.meshes[index]
            rest = (None, None) if mesh.morph_targets is None else \
                morphed_rest(mesh, weights[..., self.channels[index]])
            kernel.skin_world(world, out=positions[index], positions=rest[0], normals=rest[1],
                              normals_out=None if normals is None else normals[index])
        return positions


def skin_palette(world: np.ndarray, skin: Skin) -> np.ndarray:
    """Skinning matrices ``(K, 4, 4)``: each bone's world matrix times its inverse bind."""
    return skinning_matrices(world, np.asarray(skin.bones, dtype=np.intp), skin.inverse_bind)


def skin_positions(palette: np.ndarray, skin: Skin, positions: np.ndarray) -> np.ndarray:
    """Positions ``(V, 3)`` in mesh geometry space -> model space, blended over the skin's
    influences (``joints``/``weights`` ``(V, 4)`` or ``(V, 8)``)."""
    return LinearBlendSkin(skin.joints, skin.weights, positions).skin(palette)


def mesh_positions(asset: Asset, world: np.ndarray,
                   weights: np.ndarray | None = None) -> list[np.ndarray]:
    """Model-space positions ``(V, 3)`` float32 of every mesh of ``asset`` for world matrices
    and blend channel weights (the asset's numbering; default: the rest weights)."""
    skinner = MeshSkinner(asset)
    positions, _ = skinner.outputs()
    return skinner.skin(world, positions, weights=weights)
