"""Linear blend skinning: the one kernel of the runtime's CPU path (``sinewy.anim``) and of the
converter's influence-cut measure (``sinewy.fbx``), so both compute a skinned vertex alike.

``skinned = sum_j w_j * palette[joint_j] @ p``: the palette matrices of each vertex's influences
(any number per vertex: 4 or 8 in a stored skin, more in a raw one) are blended first, then
applied once to the position (and, without the translation, to the normal). A palette has any
leading batch axes (frames, characters): ``(..., K, 3 or 4, 4)``, of which the top three rows
are used. ``LinearBlendSkin`` binds one vertex set and keeps its scratch arrays, so a frame
with ``out=`` allocates nothing. In a skin wider than 4, the vertices that use only their first 4
influences blend those; the others blend all of theirs (in one sum, so a vertex's result does not
depend on which other vertices the skin holds). The rest positions and normals are bound, or
given per call (blend shapes moved them: ``sinewy.core.morph`` runs first); with ``place`` a
``(node, matrix)`` pair, the skinned result is placed by ``world[node] @ matrix`` (a Maya skin
moved after binding: ``Mesh.skin_to_node``).
"""

from __future__ import annotations

import numpy as np

#: Influences blended for every vertex; in wider skins all of them only for the vertices that
#: use more (weights not all 0).
BASE_INFLUENCES = 4


def skinning_matrices(world: np.ndarray, bones: np.ndarray, inverse_bind: np.ndarray, *,
                      out: np.ndarray | None = None, scratch: np.ndarray | None = None
                      ) -> np.ndarray:
    """The palette ``world[..., bones, :, :] @ inverse_bind``: ``(..., K, 4, 4)``, one skinning
    matrix per bone (mesh geometry space to model space); ``scratch`` (the gathered world
    matrices, that shape too) and ``out`` make it allocation-free."""
    gathered = np.take(world, bones, axis=-3, out=scratch, mode="clip")
    return np.matmul(gathered, inverse_bind, out=out)


class LinearBlendSkin:
    """One vertex set bound for skinning: ``joints``/``weights`` ``(V, W)`` into a palette,
    rest ``positions`` ``(V, 3)`` and optional ``normals`` ``(V, 3)``, computed in ``dtype``;
    optionally the palette's ``bones`` (node indices) and ``inverse_bind`` ``(K, 4, 4)``, and
    ``place``: ``(node, matrix)`` placing the skinned result by ``world[node] @ matrix``.

    ``skin(palette, out=..., normals_out=...)`` returns ``(..., V, 3)`` positions (and writes
    the unit skinned normals); ``skin_world(world, ...)`` makes the palette of the bound bones
    first. Both take ``positions``/``normals`` ``(..., V, 3)`` in place of the bound ones.
    Scratch arrays are kept between calls of one batch shape."""

    def __init__(self, joints: np.ndarray, weights: np.ndarray, positions: np.ndarray,
                 normals: np.ndarray | None = None, *, bones: np.ndarray | None = None,
                 inverse_bind: np.ndarray | None = None,
                 place: tuple[int, np.ndarray] | None = None, dtype: type = np.float32) -> None:
        joints = np.asarray(joints, dtype=np.intp)
        weights = np.asarray(weights, dtype=dtype)
        if joints.ndim != 2 or joints.shape != weights.shape:
            raise ValueError(f"LinearBlendSkin: joints {joints.shape} and weights "
                             f"{weights.shape}: expected the same (V, W) shape")
        positions = np.asarray(positions, dtype=dtype)
        if positions.shape != (len(joints), 3):
            raise ValueError(f"LinearBlendSkin: positions {positions.shape}: expected "
                             f"({len(joints)}, 3)")
        self.dtype = np.dtype(dtype)
        self.vertex_count = len(joints)
        base = BASE_INFLUENCES if joints.shape[1] > BASE_INFLUENCES else joints.shape[1]
        wide = np.flatnonzero(np.any(weights[:, base:] != 0, axis=1))
        if len(wide) == len(joints):  # every vertex uses them all: one blend
            base, wide = joints.shape[1], wide[:0]
        # contiguous: np.take copies a strided index array on every call
        self._joints = np.ascontiguousarray(joints[:, :base])
        self._weights = np.ascontiguousarray(weights[:, :base])
        self._wide = wide
        self._wide_joints, self._wide_weights = joints[wide], weights[wide]
        self._points = np.ones((len(joints), 4), dtype=dtype)  # homogeneous rest positions
        self._points[:, :3] = positions
        self._normals = None if normals is None else np.asarray(normals, dtype=dtype)
        self.bones = None if bones is None else np.asarray(bones, dtype=np.intp)
        self.inverse_bind = None if inverse_bind is None else np.asarray(inverse_bind, dtype)
        self.place = None if place is None else (int(place[0]), np.asarray(place[1], dtype))
        self._batch: tuple[int, ...] | None = None

    def _scratch(self, batch: tuple[int, ...]) -> None:
        if self._batch == batch:
            return
        v, w, u = self.vertex_count, self._joints.shape[1], len(self._wide)
        self._gathered = np.empty((*batch, v, w, 3, 4), self.dtype)
        self._blended = np.empty((*batch, v, 3, 4), self.dtype)
        self._wide_gathered = np.empty((*batch, u, self._wide_joints.shape[1], 3, 4), self.dtype)
        self._wide_blended = np.empty((*batch, u, 3, 4), self.dtype)
        self._raw_normals = np.empty((*batch, v, 3), self.dtype)
        self._lengths = np.empty((*batch, v), self.dtype)
        if self.bones is not None:
            self._world_rows = np.empty((*batch, len(self.bones), 4, 4), self.dtype)
            self._palette = np.empty((*batch, len(self.bones), 4, 4), self.dtype)
            self._placing = np.empty((*batch, 1, 4, 4), self.dtype)
        self._batch = batch

    def blend(self, palette: np.ndarray) -> np.ndarray:
        """Each vertex's blended matrix rows ``(..., V, 3, 4)`` (kept until the next call)."""
        palette = np.asarray(palette, dtype=self.dtype)  # no copy when it is already
        if palette.ndim < 3 or palette.shape[-2] not in (3, 4) or palette.shape[-1] != 4:
            raise ValueError(f"LinearBlendSkin: palette {palette.shape}: expected "
                             "(..., K, 3 or 4, 4)")
        rows = palette[..., :3, :]
        self._scratch(palette.shape[:-3])
        np.take(rows, self._joints, axis=-3, out=self._gathered, mode="clip")
        np.einsum("vw,...vwab->...vab", self._weights, self._gathered, out=self._blended)
        if len(self._wide):
            np.take(rows, self._wide_joints, axis=-3, out=self._wide_gathered, mode="clip")
            np.einsum("vw,...vwab->...vab", self._wide_weights, self._wide_gathered,
                      out=self._wide_blended)
            self._blended[..., self._wide, :, :] = self._wide_blended
        return self._blended

    def skin(self, palette: np.ndarray, *, out: np.ndarray | None = None,
             normals_out: np.ndarray | None = None, positions: np.ndarray | None = None,
             normals: np.ndarray | None = None) -> np.ndarray:
        """Skinned positions ``(..., V, 3)`` for ``palette`` (into ``out`` when given); with
        ``normals_out`` (and normals bound or given) also the skinned normals, normalised."""
        blended = self.blend(palette)
        if positions is None:
            skinned = np.einsum("...vab,vb->...va", blended, self._points, out=out)
        else:
            skinned = np.einsum("...vab,...vb->...va", blended[..., :3], positions, out=out)
            skinned += blended[..., 3]
        if normals_out is not None:
            normals = self._normals if normals is None else normals
            if normals is None:
                raise ValueError("LinearBlendSkin.skin: normals_out given, but no normals bound")
            raw, scale = self._raw_normals, self._lengths
            np.einsum("...vab,...vb->...va", blended[..., :3], normals, out=raw)
            np.einsum("...a,...a->...", raw, raw, out=scale)
            np.sqrt(scale, out=scale)
            np.maximum(scale, np.finfo(self.dtype).tiny, out=scale)
            np.reciprocal(scale, out=scale)
            # einsum, not a broadcast divide: that buffers (allocates) every call
            np.einsum("...a,...->...a", raw, scale, out=normals_out)
        return skinned

    def skin_world(self, world: np.ndarray, *, out: np.ndarray | None = None,
                   normals_out: np.ndarray | None = None, positions: np.ndarray | None = None,
                   normals: np.ndarray | None = None) -> np.ndarray:
        """``skin`` with the palette of the bound bones (placed by ``place``) for ``world``
        ``(..., N, 4, 4)``."""
        if self.bones is None or self.inverse_bind is None:
            raise ValueError("LinearBlendSkin.skin_world: no bones and inverse_bind bound")
        world = np.asarray(world, dtype=self.dtype)
        self._scratch(world.shape[:-3])
        palette = skinning_matrices(world, self.bones, self.inverse_bind, out=self._palette,
                                    scratch=self._world_rows)
        if self.place is not None:
            node, matrix = self.place
            np.matmul(world[..., node:node + 1, :, :], matrix, out=self._placing)
            np.matmul(self._placing, palette, out=palette)
        return self.skin(palette, out=out, normals_out=normals_out, positions=positions,
                         normals=normals)
