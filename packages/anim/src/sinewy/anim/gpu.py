"""GPU skinning with compute shaders (GLSL shipped in ``sinewy/anim/shaders``), the seed's way:

1. the batch's local matrices of every character (``PoseBatch.local_rows``, affine 3x4, from
   the App's arena) are uploaded once per frame into one storage buffer;
2. world pass (``world.comp``): one dispatch for every character, a work group per 16 of one
   hierarchy walking its depth levels with a work-group barrier between them (not a dispatch
   and a memory barrier per level): ``world = world[parent] * local``;
3. palette pass (``palette.comp``): ``world[bone] * inverse_bind`` of every skinned mesh (placed
   by ``world[node] * skin_to_node`` where the mesh has that);
4. mixer pass (``mixer.comp``): blend shapes, then linear blend skinning (up to 4 or 8
   influences) of positions and normals into the stream buffer the renderer binds as its vertex
   buffer, one pass per influence class (``stream.StreamOrder``) and whether the mesh has blend
   shapes. A blend-shaped mesh's deltas are uploaded once per asset, sparse (per vertex its
   shapes' deltas); each frame uploads every character's effective shape weights
   (``sinewy.core.morph.shape_weights`` of its ``Animator.weights``).

Nothing is read back in a frame. The vertex stream is compact: float positions and uvs, an
octahedral normal in two snorm16, u16 joints and unorm16 weights (8 to 16 words a vertex by
class). Palette, stream and chunk tables are images, not storage buffers: llvmpipe gathers from
images several times faster (docs/anim.md, GPU skinning, has the figures).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import moderngl
import numpy as np
from sinewy.core.assets import Asset, MorphTargets
from sinewy.core.morph import channel_ranges, shape_weights
from sinewy.render.assets import LoadedAsset
from sinewy.render.shader import ComputeShader
from sinewy.render.submesh import VertexSlot

from .animator import Animator
from .batch import PoseBatch
from .clips import AnimError
from .skinning import mesh_bones, mesh_place
from .stream import SkinnedMeshes, SkinnedStream, skinned_meshes, stream_order

#: Width of the images that hold long linear tables (a power of two).
IMAGE_WIDTH = 4096
GROUP = 64  # invocations per work group in the shaders
MAX_GROUPS = 65535  # work groups per dispatch (the GL minimum)
_UNUSED = 0xFFFFFFFF
WORLD_CHARACTERS = 16  # characters of one hierarchy per work group of the world pass


def octahedral(normals: np.ndarray) -> np.ndarray:
    """Unit normals ``(V, 3)`` as octahedral coordinates in two snorm16, one uint32 each
    (x in the low half), as GLSL's ``packSnorm2x16`` lays them out."""
    n = np.asarray(normals, np.float64)
    n = n / np.maximum(np.abs(n).sum(axis=1, keepdims=True), 1e-30)
    x, y = n[:, 0].copy(), n[:, 1].copy()
    below = n[:, 2] < 0
    sign = np.where(np.stack([x, y], 1) >= 0, 1.0, -1.0)
    x[below] = (1 - np.abs(n[below, 1])) * sign[below, 0]
    y[below] = (1 - np.abs(n[below, 0])) * sign[below, 1]
    q = np.rint(np.clip(np.stack([x, y], 1), -1, 1) * 32767).astype(np.int32) & 0xFFFF
    return (q[:, 0] | (q[:, 1] << 16)).astype(np.uint32)


def unorm_weights(weights: np.ndarray) -> np.ndarray:
    """Weights ``(V, W)`` as unorm16 whose sum per vertex is exactly 65535 (the rounding left
    over goes to the largest), uint32."""
    w = np.asarray(weights, np.float64)
    w = w / np.where(w.sum(axis=1, keepdims=True) > 0, w.sum(axis=1, keepdims=True), 1.0)
    q = np.rint(w * 65535).astype(np.int64)
    q[np.arange(len(q)), np.argmax(w, axis=1)] += 65535 - q.sum(axis=1)
    return np.clip(q, 0, 65535).astype(np.uint32)


#: Texels a vertex takes in the stream, per influence class.
TEXELS = {1: 2, 2: 2, 4: 3, 8: 4}


def pack_stream(loaded: LoadedAsset, index: int) -> np.ndarray:
    """Mesh ``index``'s vertex stream: ``(texels, 4)`` uint32, its vertices in stream order,
    each class laid out as ``mixer.comp`` reads it (``TEXELS[class]`` texels a vertex)."""
    mesh, order = loaded.asset.meshes[index], stream_order(loaded, index)
    at = order.order
    count = len(at)
    width = 8 if order.joints.shape[1] > 4 else 4
    joints = np.zeros((count, 8), np.uint32)
    weights = np.zeros((count, 8), np.uint32)
    joints[:, :order.joints.shape[1]] = order.joints
    weights[:, :width] = unorm_weights(np.pad(order.weights, ((0, 0), (0, width -
                                                                     order.weights.shape[1]))))
    pairs = joints[:, 0::2] | (joints[:, 1::2] << 16)
    weight_pairs = weights[:, 0::2] | (weights[:, 1::2] << 16)
    words = np.zeros((count, 16), np.uint32)  # every texel a vertex may take, then cut
    words[:, 0:3] = np.asarray(mesh.positions, np.float32)[at].view(np.uint32)
    uvs = np.ascontiguousarray(np.asarray(mesh.uvs, np.float32)[at]).view(np.uint32)
    words[:, 3], words[:, 4] = uvs[:, 0], uvs[:, 1]
    words[:, 5] = octahedral(np.asarray(mesh.normals)[at])
    words[:, 6] = pairs[:, 0]
    parts = []
    for influences, (first, size) in order.ranges.items():
        rows = words[first:first + size]
        if influences == 2:
            rows[:, 7] = weight_pairs[first:first + size, 0]
        elif influences > 2:
            rows[:, 7] = pairs[first:first + size, 1]
            rows[:, 8:12] = np.c_[weight_pairs[first:first + size, :2],
                                  pairs[first:first + size, 2:]]
            rows[:, 12:14] = weight_pairs[first:first + size, 2:]
        parts.append(rows[:, :TEXELS[influences] * 4].reshape(-1, 4))
    return np.concatenate(parts) if parts else np.zeros((0, 4), np.uint32)


def pack_morphs(targets: MorphTargets, order: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A blend-shaped mesh's deltas for ``mixer.comp``: per stream vertex the start of its
    entries ``(V + 1,)`` uint32, and the entries ``(E, 2, 4)`` float32: (position delta, shape
    index as uint bits), (normal delta, 0), sorted by stream vertex."""
    place = np.empty(len(order), np.intp)
    place[order] = np.arange(len(order))
    counts = targets.shape_ranges[:, 1].astype(np.intp)
    shapes = np.repeat(np.arange(len(counts), dtype=np.float32), counts)
    firsts = targets.shape_ranges[:, 0].astype(np.intp)
    picks = np.concatenate([np.arange(a, a + n) for a, n in zip(firsts, counts, strict=True)]
                           + [np.zeros(0, np.intp)])
    at = place[targets.vertices[picks].astype(np.intp)]
    by_vertex = np.argsort(at, kind="stable")
    entries = np.zeros((len(picks), 2, 4), np.float32)
    entries[:, 0, :3] = targets.position_deltas[picks][by_vertex]
    entries[:, 0, 3] = shapes[by_vertex]
    entries[:, 1, :3] = targets.normal_deltas[picks][by_vertex]
    starts = np.concatenate([[0], np.cumsum(np.bincount(at, minlength=len(order)))])
    return starts.astype(np.uint32), entries


def _rows34(matrices: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(matrices, np.float32)[..., :3, :]).reshape(-1, 4)


def _image_data(words: np.ndarray, texel_count: int) -> tuple[tuple[int, int], np.ndarray]:
    """An image size holding ``texel_count`` texels (rows of IMAGE_WIDTH) and ``words`` padded
    to it."""
    height = max(1, -(-texel_count // IMAGE_WIDTH))
    data = np.zeros(IMAGE_WIDTH * height * 4, words.dtype)
    data[:words.size] = words.ravel()
    return (IMAGE_WIDTH, height), data


@dataclass(frozen=True)
class _AssetMesh:
    """One asset mesh in the GPU tables: its first inverse bind, bone nodes, per influence
    class (first stream texel, first stream vertex, vertex count), its ``place`` (node,
    skin_to_node's bind index) and its blend shapes (first morph start, shape count)."""

    bind_base: int
    bones: np.ndarray
    classes: dict[int, tuple[int, int, int]]
    place: tuple[int, int] | None
    morphs: tuple[int, int] | None


class GpuSkinning(SkinnedStream):
    """World, palette and mixer passes for every skinned instance of a ``PoseBatch``, in
    ``ctx`` (OpenGL 4.3 compute). ``layout(batch, instances)`` when they change, then
    ``run(batch)`` each frame."""

    def __init__(self, ctx: moderngl.Context) -> None:
        super().__init__(ctx)
        defines = {"IMAGE_WIDTH": f"{IMAGE_WIDTH}u"}
        package = "sinewy.anim"
        self.world_pass = ComputeShader.from_package(package, "shaders/world.comp")
        self.palette_pass = ComputeShader.from_package(package, "shaders/palette.comp", defines)
        self.mixers = {(influences, morphs): ComputeShader.from_package(
            package, "shaders/mixer.comp",
            {**defines, "INFLUENCES": influences, "TEXELS": texels, "MORPHS": int(morphs)})
            for influences, texels in TEXELS.items() for morphs in (False, True)}
        self._gl: dict[str, moderngl.Buffer | moderngl.Texture] = {}
        # per asset id: per mesh an _AssetMesh
        self._assets: dict[int, list[_AssetMesh]] = {}
        self._keep: list[Asset] = []
        # every asset's inverse binds (and skin_to_node matrices), 3 rows each
        self._binds = np.zeros((0, 4), np.float32)
        self._stream = np.zeros((0, 4), np.uint32)  # every asset's vertex stream texels
        self._morph_starts = np.zeros(1, np.uint32)  # every blend-shaped mesh's, then a 0
        self._morph_deltas = np.zeros((0, 2, 4), np.float32)
        self._groups = 0  # work groups of the world pass
        # (influences, blend-shaped) -> (first chunk, chunks)
        self._chunks: dict[tuple[int, bool], tuple[int, int]] = {}
        self._entries = 0
        self._shape_weights = np.zeros(1, np.float32)  # this frame's, every instance's mesh
        self._weighted: list[tuple[SkinnedMeshes, int, MorphTargets, slice, int]] = []

    # layout ------------------------------------------------------------------------------

    def _laid_out(self, batch: PoseBatch) -> None:
        for instance in self.instances:
            self._add_asset(instance.loaded)
        rows = len(batch.local_rows)
        self._set_buffer("locals", rows * 48)
        self._set_buffer("worlds", rows * 48)
        groups, tree = world_tables(batch)
        self._groups = len(groups)
        self._write_buffer("groups", groups if len(groups) else np.zeros((1, 4), np.uint32))
        self._write_buffer("tree", tree if len(tree) else np.zeros(1, np.uint32))
        palette, chunks = [], {key: [] for key in self.mixers}
        self._entries, self._weighted, weight_count = 0, [], 0
        for block in self.blocks:
            mesh = self._assets[id(block.loaded.asset)][block.mesh]
            bones = mesh.bones
            channels = channel_ranges(block.loaded.asset)[block.mesh]
            for k, instance in enumerate(block.members):
                offset = batch.offset_of(instance.animator)
                place = (_UNUSED, 0) if mesh.place is None else (offset + mesh.place[0],
                                                                 mesh.place[1])
                palette.append(np.stack([offset + bones, mesh.bind_base + np.arange(len(bones)),
                                         np.full(len(bones), place[0]),
                                         np.full(len(bones), place[1])], 1))
                out_base = block.base + k * block.vertex_count
                morph_start, weight_base = 0, weight_count
                if mesh.morphs is not None:
                    morph_start, shapes = mesh.morphs
                    targets = block.loaded.asset.meshes[block.mesh].morph_targets
                    self._weighted.append((instance, weight_base, targets, channels, shapes))
                    weight_count += shapes
                for influences, (texel_base, first, count) in mesh.classes.items():
                    starts = np.arange(0, count, GROUP)
                    chunks[influences, mesh.morphs is not None].append(np.stack([
                        texel_base + starts * TEXELS[influences],
                        np.full_like(starts, self._entries), out_base + first + starts,
                        np.minimum(GROUP, count - starts), morph_start + first + starts,
                        np.full_like(starts, weight_base)], 1))
                self._entries += len(bones)
        self._write_buffer("entries", np.concatenate(palette) if palette
                           else np.zeros((1, 4), np.uint32))
        self._set_image("palette", max(self._entries, 1) * 3, "f4")
        self._shape_weights = np.zeros(max(weight_count, 1), np.float32)
        self._set_buffer("morph_weights", self._shape_weights.nbytes)
        parts, self._chunks, first = [], {}, 0
        for key, found in chunks.items():
            if found:
                parts.append(np.concatenate(found))
                self._chunks[key] = (first, len(parts[-1]))
                first += len(parts[-1])
        table = (np.concatenate(parts) if parts else np.zeros((1, 6))).astype(np.uint32)
        self._write_image("chunks", table[:, :4], len(table))
        self._write_buffer("morph_chunks", table[:, 4:])

    def _add_asset(self, loaded: LoadedAsset) -> None:
        """Pack a new asset's streams and inverse binds (once per asset) into the tables."""
        asset = loaded.asset
        if id(asset) in self._assets:
            return
        meshes = []
        for index, mesh in enumerate(asset.meshes):
            bones, inverse_bind, _joints, _weights = mesh_bones(asset, index)
            order = stream_order(loaded, index)
            classes, texel = {}, len(self._stream)
            for influences, (first, count) in order.ranges.items():
                classes[influences] = (texel, first, count)
                texel += count * TEXELS[influences]
            bind_base = len(self._binds) // 3
            binds = [_rows34(inverse_bind)]
            place = mesh_place(asset, index)
            if place is not None:
                binds.append(_rows34(place[1][None]))
                place = (place[0], bind_base + len(bones))
            morphs = None
            if mesh.morph_targets is not None:
                starts, deltas = pack_morphs(mesh.morph_targets, order.order)
                morphs = (len(self._morph_starts) - 1, len(mesh.morph_targets.shape_weights))
                self._morph_starts = np.concatenate([
                    self._morph_starts[:-1], starts + len(self._morph_deltas), [0]])
                self._morph_deltas = np.concatenate([self._morph_deltas, deltas])
            meshes.append(_AssetMesh(bind_base, np.asarray(bones, np.int64), classes, place,
                                     morphs))
            self._binds = np.concatenate([self._binds, *binds])
            self._stream = np.concatenate([self._stream, pack_stream(loaded, index)])
        self._assets[id(asset)] = meshes
        self._keep.append(asset)  # the ids above stay this asset's
        self._write_buffer("binds", self._binds)
        self._write_buffer("morph_starts", self._morph_starts)
        self._write_buffer("morph_deltas", self._morph_deltas.reshape(-1, 4) if
                           len(self._morph_deltas) else np.zeros((2, 4), np.float32))
        self._write_image("stream", self._stream, len(self._stream))

    def _set_buffer(self, name: str, size: int) -> moderngl.Buffer:
        buffer = self._gl.get(name)
        if buffer is None or buffer.size < size:
            if buffer is not None:
                buffer.release()
            buffer = self._gl[name] = self.ctx.buffer(reserve=max(size, 16))
        return buffer

    def _write_buffer(self, name: str, data: np.ndarray) -> None:
        dtype = np.float32 if data.dtype.kind == "f" else np.uint32
        data = np.ascontiguousarray(data, dtype=dtype)
        self._set_buffer(name, data.nbytes).write(data)

    def _set_image(self, name: str, texels: int, dtype: str) -> moderngl.Texture:
        size = (IMAGE_WIDTH, max(1, -(-texels // IMAGE_WIDTH)))
        image = self._gl.get(name)
        if image is None or image.size[1] < size[1]:
            if image is not None:
                image.release()
            image = self._gl[name] = self.ctx.texture(size, 4, dtype=dtype)
        return image

    def _write_image(self, name: str, words: np.ndarray, texels: int) -> None:
        image = self._gl.get(name)
        if image is not None:
            image.release()
        size, data = _image_data(words, texels)
        self._gl[name] = self.ctx.texture(size, 4, data.tobytes(), dtype="u4")

    # the frame ---------------------------------------------------------------------------

    def run(self, batch: PoseBatch) -> None:
        """Upload the batch's local matrices and skin every instance (no read-back)."""
        if not self.vertex_total:
            return
        ctx, gl = self.ctx, self._gl
        gl["locals"].write(batch.local_rows)
        gl["locals"].bind_to_storage_buffer(0)
        gl["worlds"].bind_to_storage_buffer(1)
        gl["groups"].bind_to_storage_buffer(2)
        gl["tree"].bind_to_storage_buffer(3)
        world = self.world_pass.program(ctx)
        for start in range(0, self._groups, MAX_GROUPS):
            world["u_group_offset"].value = start
            world.run(min(MAX_GROUPS, self._groups - start))
        ctx.memory_barrier(moderngl.SHADER_STORAGE_BARRIER_BIT)
        gl["binds"].bind_to_storage_buffer(3)
        gl["entries"].bind_to_storage_buffer(4)
        gl["palette"].bind_to_image(0, read=False, write=True)
        palette = self.palette_pass.program(ctx)
        palette["u_count"].value = self._entries
        palette.run(-(-self._entries // GROUP))
        ctx.memory_barrier(moderngl.SHADER_IMAGE_ACCESS_BARRIER_BIT)
        gl["palette"].bind_to_image(0, read=True, write=False)
        gl["stream"].bind_to_image(1, read=True, write=False)
        gl["chunks"].bind_to_image(2, read=True, write=False)
        if self._weighted:
            self._upload_shape_weights()
        for binding, name in enumerate(("morph_starts", "morph_deltas", "morph_weights",
                                        "morph_chunks")):
            gl[name].bind_to_storage_buffer(binding)
        self.vertex_buffer(ctx).bind_to_storage_buffer(5)
        for key, (first, count) in self._chunks.items():
            mixer = self.mixers[key].program(ctx)
            for start in range(0, count, MAX_GROUPS):
                if "u_chunk_offset" in mixer:
                    mixer["u_chunk_offset"].value = first + start
                mixer.run(min(MAX_GROUPS, count - start))
        ctx.memory_barrier(moderngl.VERTEX_ATTRIB_ARRAY_BARRIER_BIT)

    def _upload_shape_weights(self) -> None:
        """Every blend-shaped instance mesh's effective shape weights of this frame."""
        weights = self._shape_weights
        for instance, base, targets, channels, shapes in self._weighted:
            shape_weights(targets, instance.animator.weights[channels],
                          out=weights[base:base + shapes])
        self._gl["morph_weights"].write(weights)

    def release(self) -> None:
        """Free every GL object."""
        super().release()
        for owner in self._gl.values():
            owner.release()
        self._gl.clear()
        for shader in (self.world_pass, self.palette_pass, *self.mixers.values()):
            shader.release(self.ctx)


def world_tables(batch: PoseBatch) -> tuple[np.ndarray, np.ndarray]:
    """The world pass's tables (uint32): per work group (up to ``WORLD_CHARACTERS`` members of
    one hierarchy, consecutive rows) ``(first row, parents at, level bounds at, members << 16 |
    levels)``, and the tree: per hierarchy its parents (local indices, ~0 for roots) and its
    levels' ``(start, end)`` rows."""
    groups, parts, at = [], [], 0
    for kind in batch.kinds:
        skeleton = kind.skeleton
        parents = np.where(skeleton.parents < 0, _UNUSED, skeleton.parents)
        bounds = np.asarray(skeleton.levels).reshape(-1)
        levels = len(skeleton.levels)
        for first in range(0, kind.count, WORLD_CHARACTERS):
            members = min(WORLD_CHARACTERS, kind.count - first)
            groups.append((kind.start + first * len(skeleton), at, at + len(parents),
                           members << 16 | levels))
        parts += [parents, bounds]
        at += len(parents) + len(bounds)
    tree = np.concatenate(parts).astype(np.uint32) if parts else np.zeros(0, np.uint32)
    return np.array(groups, np.uint32).reshape(-1, 4), tree


def skin_once(asset: Asset, animator: Animator) -> list[tuple[np.ndarray, np.ndarray]]:
    """``(positions, normals)`` of every mesh of ``asset`` posed by ``animator``, skinned on the
    GPU in a headless context of its own and read back (``sinewy-anim pose --gpu``, tests)."""
    try:
        ctx = moderngl.create_standalone_context(backend="egl", require=430)
    except Exception as error:
        raise AnimError(f"GPU skinning needs a headless EGL OpenGL 4.3 context: "
                        f"{' '.join(str(error).split())}") from None
    try:
        with ctx:
            stream = GpuSkinning(ctx)
            loaded = LoadedAsset(Path(asset.metadata.get("source", "asset")), asset, [])
            loaded.meshes = skinned_meshes(loaded)
            instance = SkinnedMeshes(loaded, animator, [VertexSlot(stream) for _ in asset.meshes])
            stream.layout(animator.batch, [instance])
            stream.run(animator.batch)
            result = stream.read(instance)
            stream.release()
    finally:
        ctx.release()
    return result
