"""The skinned vertex stream: every spawned character's meshes, skinned each frame into one
vertex buffer that the render plugin draws from (``sinewy.render.submesh``).

``SkinnedMeshes`` (a component, on an instance's root entity) ties an Animator to a loaded asset
and holds one ``VertexSlot`` per mesh. ``SkinnedStream`` lays the instances out (the instances of
one asset mesh next to each other, so the CPU path skins them in one call) and sets each slot's
base vertex; ``CpuSkinning`` fills the stream with numpy and uploads it once per frame, and
``sinewy.anim.gpu.GpuSkinning`` computes it on the GPU.

In the stream a mesh's vertices are sorted by how many influences they use (1, 2, up to 4, up
to 8: ``StreamOrder``), so that the GPU skins each class with a pass that reads only what that
class needs (most vertices of a character follow one or two bones); the drawn index buffer
follows the order (``skinned_meshes``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import moderngl
import numpy as np
from sinewy.core.morph import channel_ranges
from sinewy.core.skinning import LinearBlendSkin
from sinewy.render.assets import LoadedAsset
from sinewy.render.submesh import VERTEX_FLOATS, MeshData, VertexSlot

from .animator import Animator
from .batch import PoseBatch
from .skinning import mesh_bones, mesh_place, morphed_rest

#: Influence classes: a vertex is in the first class that holds its influences.
CLASSES = (1, 2, 4, 8)


@dataclass(frozen=True, eq=False)
class StreamOrder:
    """A mesh's vertices in stream order: ``order`` (stream position -> mesh vertex, each
    vertex's influences sorted heaviest first in ``joints``/``weights``) and, per influence
    class, its ``(first, count)`` positions."""

    order: np.ndarray
    ranges: dict[int, tuple[int, int]]
    joints: np.ndarray  # (V, W) in stream order, heaviest first
    weights: np.ndarray


def stream_order(loaded: LoadedAsset, index: int) -> StreamOrder:
    """Mesh ``index``'s stream order (made once per asset)."""
    orders = loaded.derived.get("anim.stream_orders")
    if orders is None:
        orders = loaded.derived["anim.stream_orders"] = [
            _stream_order(loaded, i) for i in range(len(loaded.asset.meshes))]
    return orders[index]


def _stream_order(loaded: LoadedAsset, index: int) -> StreamOrder:
    _bones, _binds, joints, weights = mesh_bones(loaded.asset, index)
    heaviest = np.argsort(-np.asarray(weights), axis=1, kind="stable")
    joints = np.take_along_axis(np.asarray(joints), heaviest, axis=1)
    weights = np.take_along_axis(np.asarray(weights), heaviest, axis=1)
    used = np.count_nonzero(weights, axis=1)
    classes = np.searchsorted(CLASSES, np.maximum(used, 1))
    order = np.argsort(classes, kind="stable")
    counts = np.bincount(classes, minlength=len(CLASSES))
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    ranges = {CLASSES[c]: (int(starts[c]), int(counts[c])) for c in range(len(CLASSES))
              if counts[c]}
    return StreamOrder(order, ranges, joints[order], weights[order])


def skinned_meshes(loaded: LoadedAsset) -> list[MeshData]:
    """The meshes of ``loaded`` as drawn from the skinned stream (vertices in stream order),
    made once per asset."""
    meshes = loaded.derived.get("anim.skinned_meshes")
    if meshes is None:
        meshes = loaded.derived["anim.skinned_meshes"] = [
            MeshData(mesh, stream_order(loaded, i).order)
            for i, mesh in enumerate(loaded.asset.meshes)]
    return meshes


@dataclass(eq=False)
class SkinnedMeshes:
    """Component: ``animator`` poses ``loaded``'s meshes; ``slots`` (one per mesh) are where
    this instance's skinned vertices lie in the stream."""

    loaded: LoadedAsset
    animator: Animator
    slots: list[VertexSlot] = field(default_factory=list)


@dataclass(eq=False)
class _Block:
    """The instances of one asset mesh, one after another from vertex ``base``."""

    loaded: LoadedAsset
    mesh: int
    members: list[SkinnedMeshes]
    base: int

    @property
    def vertex_count(self) -> int:
        return self.loaded.asset.meshes[self.mesh].vertex_count

    @property
    def stop(self) -> int:
        return self.base + len(self.members) * self.vertex_count


class SkinnedStream:
    """The layout of the skinned vertices of ``instances`` and the vertex buffer holding them
    (a ``VertexSource``: ``generation`` changes when the buffer is replaced)."""

    def __init__(self, ctx: moderngl.Context) -> None:
        self.ctx = ctx
        self.generation = 0
        self.instances: list[SkinnedMeshes] = []
        self.blocks: list[_Block] = []
        self.vertex_total = 0
        self._buffer: moderngl.Buffer | None = None
        self._key: tuple[int, ...] | None = None

    def vertex_buffer(self, ctx: moderngl.Context) -> moderngl.Buffer:
        """The skinned vertex buffer (two vec4 per vertex)."""
        if ctx is not self.ctx:
            raise RuntimeError("SkinnedStream: the vertex buffer lives in another GL context")
        if self._buffer is None:
            self._grow(self.vertex_total)
        assert self._buffer is not None
        return self._buffer

    def layout(self, batch: PoseBatch, instances: Sequence[SkinnedMeshes]) -> bool:
        """Lay ``instances`` out again when they or ``batch``'s rows changed; True if so."""
        key = (batch.layout_version, *(id(i) for i in instances))
        if key == self._key:
            return False
        for instance in instances:
            if instance.animator.batch is not batch:
                raise ValueError(f"SkinnedStream: {instance.animator!r} is not in the batch")
            channels = instance.loaded.asset.blend_channel_offsets()[-1]
            if len(instance.animator.weights) != channels:
                raise ValueError(f"SkinnedStream: {instance.animator!r} has "
                                 f"{len(instance.animator.weights)} blend channel weights, "
                                 f"{instance.loaded.path.name} {channels} (make it with "
                                 "Animator.for_asset)")
        by_asset: dict[int, list[SkinnedMeshes]] = {}
        for instance in instances:
            by_asset.setdefault(id(instance.loaded), []).append(instance)
        self.blocks, base = [], 0
        for members in by_asset.values():
            for mesh in range(len(members[0].loaded.asset.meshes)):
                block = _Block(members[0].loaded, mesh, members, base)
                for k, instance in enumerate(members):
                    instance.slots[mesh].base = base + k * block.vertex_count
                self.blocks.append(block)
                base = block.stop
        self.instances, self.vertex_total = list(instances), base
        if self._buffer is not None and self._buffer.size < max(base, 1) * VERTEX_FLOATS * 4:
            self._grow(base)
        self._key = key
        self._laid_out(batch)
        return True

    def _grow(self, vertices: int) -> None:
        if self._buffer is not None:
            self._buffer.release()
        size = max(vertices * 3 // 2, 256) * VERTEX_FLOATS * 4
        self._buffer = self.ctx.buffer(reserve=size)
        self.generation += 1

    def _laid_out(self, batch: PoseBatch) -> None:
        """Subclasses: make what the new layout needs."""

    def rows(self, batch: PoseBatch, block: _Block) -> np.ndarray:
        """``(M, N)`` batch rows of the nodes of each member of ``block``."""
        size = len(block.loaded.asset.nodes)
        return (np.array([batch.offset_of(m.animator) for m in block.members])[:, None]
                + np.arange(size)[None, :])

    def read(self, instance: SkinnedMeshes) -> list[tuple[np.ndarray, np.ndarray]]:
        """``(positions, normals)`` of each mesh of ``instance`` (in the mesh's vertex order)
        read back from the GPU, for tests and tools: a frame never reads back."""
        self.ctx.finish()
        out = []
        for index, (mesh, slot) in enumerate(zip(instance.loaded.asset.meshes, instance.slots,
                                                 strict=True)):
            size = mesh.vertex_count * VERTEX_FLOATS * 4
            data = self.vertex_buffer(self.ctx).read(size, offset=slot.base * VERTEX_FLOATS * 4
                                                     ) if size else b""
            stream = np.empty((mesh.vertex_count, VERTEX_FLOATS), np.float32)
            stream[stream_order(instance.loaded, index).order] = np.frombuffer(
                data, np.float32).reshape(-1, VERTEX_FLOATS)
            out.append((stream[:, :3], stream[:, 4:7]))
        return out

    def release(self) -> None:
        """Free the GL objects."""
        if self._buffer is not None:
            self._buffer.release()
            self._buffer = None


class CpuSkinning(SkinnedStream):
    """The numpy path: each asset mesh's instances skinned in one kernel call (the core
    kernel, over the mesh's vertices in stream order; blend shapes first, per instance at its
    animator's weights), the stream uploaded once per frame."""

    def _laid_out(self, batch: PoseBatch) -> None:
        self._stream = np.zeros((self.vertex_total, VERTEX_FLOATS), np.float32)
        self._work = []
        for block in self.blocks:
            kernel, uvs = self._kernel(block.loaded, block.mesh)
            view = self._stream[block.base:block.stop].reshape(len(block.members), -1,
                                                               VERTEX_FLOATS)
            view[..., 3], view[..., 7] = uvs[:, 0], uvs[:, 1]
            rows = self.rows(batch, block)
            shape = (len(block.members), kernel.vertex_count, 3)
            self._work.append((block, kernel, rows, np.empty((*rows.shape, 4, 4), np.float32),
                               np.empty(shape, np.float32), np.empty(shape, np.float32), view))

    @staticmethod
    def _kernel(loaded: LoadedAsset, index: int) -> tuple[LinearBlendSkin, np.ndarray]:
        """The kernel of mesh ``index`` over its vertices in stream order, and their uvs."""
        kernels = loaded.derived.setdefault("anim.cpu_kernels", {})
        if index not in kernels:
            mesh, order = loaded.asset.meshes[index], stream_order(loaded, index)
            bones, binds, _joints, _weights = mesh_bones(loaded.asset, index)
            at = order.order
            kernels[index] = (LinearBlendSkin(order.joints, order.weights, mesh.positions[at],
                                              mesh.normals[at], bones=bones, inverse_bind=binds,
                                              place=mesh_place(loaded.asset, index)),
                              np.asarray(mesh.uvs)[at])
        return kernels[index]

    def run(self, batch: PoseBatch) -> None:
        """Skin every instance for the batch's world matrices and upload the stream."""
        if not self.vertex_total:
            return
        for block, kernel, rows, world, positions, normals, view in self._work:
            np.take(batch.world_matrices(), rows, axis=0, out=world)
            rest = self._morphed(block)
            kernel.skin_world(world, out=positions, normals_out=normals, positions=rest[0],
                              normals=rest[1])
            view[..., 0:3], view[..., 4:7] = positions, normals
        self.vertex_buffer(self.ctx).write(self._stream)

    @staticmethod
    def _morphed(block: _Block) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The rest vertices (stream order) of each member, moved by its blend shapes."""
        asset = block.loaded.asset
        mesh = asset.meshes[block.mesh]
        if mesh.morph_targets is None:
            return None, None
        channels = channel_ranges(asset)[block.mesh]
        weights = np.stack([m.animator.weights[channels] for m in block.members])
        return morphed_rest(mesh, weights, stream_order(block.loaded, block.mesh).order)
