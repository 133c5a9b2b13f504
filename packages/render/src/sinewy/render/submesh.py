"""Meshes of loaded assets drawn submesh by submesh, static or from a skinned vertex stream.

A ``MeshData`` is one mesh of an asset on the GPU: its triangles (one index buffer, the
submeshes as ranges of it) and, for a static mesh, its vertices; uploaded once per GL context
and shared by every instance. A ``Submesh`` component draws one range with a material at its
entity's Transform. Its vertices are the mesh's own, or a ``VertexSlot``: one copy of the mesh's
vertices in a buffer written on the GPU each frame (skinned characters), which the draw binds
directly as its vertex buffer.

Vertices are two vec4 each: position and u, normal and v (``in_position_u``, ``in_normal_v``).
Every submesh sharing shader, material, mesh, range and vertex buffer is one
``glMultiDrawElementsIndirect`` per view, of the members inside it (frustum culling by
bounding spheres): a command per skinned instance (its base vertex in the stream), an
instanced command per run of static ones. The model matrices are written once per frame into one
buffer read as an instanced attribute (each command's base instance picks its first): attribute
fetch is vectorised in llvmpipe where a storage-buffer load per vertex is not.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import moderngl
import numpy as np
from sinewy.core.assets import Mesh
from sinewy.core.math import affine_inverse
from sinewy.core.store import Watch, check_world
from sinewy.render.culling import bounding_sphere, runs, visible, world_spheres
from sinewy.render.graphics import (
    DEFAULT_MATERIAL,
    DirectionalLight,
    GLOwners,
    apply_material,
    camera_eye,
    cull_faces,
    eye_distances,
    is_blended,
    state_order,
)
from sinewy.render.material import Material, Texture
from sinewy.render.pbr import DEPTH_SUBMESH_SHADER, PBR_SUBMESH_SHADER, PbrMaterial, casts_shadow
from sinewy.render.shader import Shader, require_inputs
from sinewy.render.transform import Transform, Transforms

#: Floats per vertex of a drawn stream: position, u, normal, v.
VERTEX_FLOATS = 8
VERTEX_FORMAT = "4f 4f"
SUBMESH_INPUTS = ("u_view_proj", "in_model")
_COMMAND = 5  # uint32 per indirect command: count, instances, first index, base vertex, base
#: A skinned submesh is culled by its rest pose's bounding sphere this many times larger (a pose
#: reaches past the rest one).
SKINNED_MARGIN = 1.5


def submesh_shader() -> Shader:
    """The default lit shader of submeshes (``submesh.vert`` + ``mesh.frag``)."""
    return Shader("submesh.vert", "mesh.frag")


DEFAULT_SUBMESH_SHADER = submesh_shader()


def vertex_stream(positions: np.ndarray, normals: np.ndarray, uvs: np.ndarray) -> np.ndarray:
    """The ``(V, 8)`` float32 drawn stream of positions, normals and uvs."""
    stream = np.empty((len(positions), VERTEX_FLOATS), np.float32)
    stream[:, 0:3], stream[:, 3] = positions, uvs[:, 0]
    stream[:, 4:7], stream[:, 7] = normals, uvs[:, 1]
    return stream


class MeshData:
    """One mesh of an asset for drawing: its index buffer and submesh ranges, and (for static
    drawing) its vertices placed by ``geometry_to_node``. GPU buffers are made once per
    context, the first time a submesh of it is drawn. With ``order`` (drawn vertex -> mesh
    vertex, a permutation) the vertices are drawn in that order and the indices follow."""

    def __init__(self, mesh: Mesh, order: np.ndarray | None = None) -> None:
        self.name = mesh.name
        self.vertex_count = mesh.vertex_count
        self.order = None if order is None else np.asarray(order, dtype=np.intp)
        indices = np.asarray(mesh.indices, dtype=np.intp)
        if self.order is not None:
            if not np.array_equal(np.sort(self.order), np.arange(mesh.vertex_count)):
                raise ValueError(f"MeshData {mesh.name!r}: order is not a permutation of its "
                                 f"{mesh.vertex_count} vertices")
            place = np.empty(mesh.vertex_count, np.intp)
            place[self.order] = np.arange(mesh.vertex_count)
            indices = place[indices]
        self.indices = np.ascontiguousarray(indices, dtype=np.uint32)
        self.parts = np.asarray(mesh.submeshes, dtype=np.int64)[:, :2]  # (first, count)
        self.materials = list(mesh.materials)
        self._mesh = mesh
        self._sphere: tuple[np.ndarray, float] | None = None
        self._gpu: dict[int, tuple[moderngl.Context, moderngl.Buffer, moderngl.Buffer | None]] = {}

    def __repr__(self) -> str:
        return f"MeshData({self.name!r}, {self.vertex_count} vertices, {len(self.parts)} parts)"

    def static_vertices(self) -> np.ndarray:
        """The mesh's vertices in its node's space (``geometry_to_node`` applied)."""
        mesh = self._mesh
        place = np.asarray(mesh.geometry_to_node, np.float32)
        positions = mesh.positions @ place[:3, :3].T + place[:3, 3]
        normals = mesh.normals @ affine_inverse(place)[:3, :3]  # the inverse transpose
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
        stream = vertex_stream(positions, normals, np.asarray(mesh.uvs))
        return stream if self.order is None else stream[self.order]

    def bounds(self, *, skinned: bool = False) -> tuple[np.ndarray, float]:
        """(centre, radius) of a sphere holding the static vertices; ``skinned``: the radius
        times ``SKINNED_MARGIN``."""
        if self._sphere is None:
            self._sphere = bounding_sphere(self.static_vertices()[:, :3])
        centre, radius = self._sphere
        return centre, radius * (SKINNED_MARGIN if skinned else 1.0)

    def index_buffer(self, ctx: moderngl.Context) -> moderngl.Buffer:
        """The index buffer (uint32) in ``ctx``."""
        return self._buffers(ctx, static=False)[1]

    def vertex_buffer(self, ctx: moderngl.Context) -> moderngl.Buffer:
        """The static vertex buffer in ``ctx`` (made on first use)."""
        buffer = self._buffers(ctx, static=True)[2]
        assert buffer is not None
        return buffer

    def _buffers(self, ctx: moderngl.Context, *, static: bool
                 ) -> tuple[moderngl.Context, moderngl.Buffer, moderngl.Buffer | None]:
        cached = self._gpu.get(id(ctx))
        if cached is None or cached[0] is not ctx:
            cached = (ctx, ctx.buffer(self.indices.tobytes()), None)
        if static and cached[2] is None:
            cached = (ctx, cached[1], ctx.buffer(self.static_vertices().tobytes()))
        self._gpu[id(ctx)] = cached
        return cached

    def release(self, ctx: moderngl.Context) -> None:
        """Free this mesh's buffers in ``ctx``."""
        cached = self._gpu.pop(id(ctx), None)
        if cached is not None:
            for buffer in cached[1:]:
                if buffer is not None:
                    buffer.release()


class VertexSource(Protocol):
    """A buffer of drawn vertex streams (the skinned output of many instances);
    ``generation`` changes whenever the buffer is replaced (grown)."""

    generation: int

    def vertex_buffer(self, ctx: moderngl.Context) -> moderngl.Buffer:
        """The vertex buffer in ``ctx``."""


@dataclass(eq=False)
class VertexSlot:
    """One instance's copy of a mesh's vertices in ``source``, from vertex ``base`` on (its
    owner moves ``base`` when the stream is laid out again)."""

    source: VertexSource
    base: int = 0


@dataclass(eq=False)
class Submesh:
    """Component: part ``part`` of ``mesh`` drawn with ``material`` (a per-submesh material
    plugs in here) and ``shader`` (the PBR one for a ``PbrMaterial``) at the entity's
    Transform; its vertices are the mesh's own (``vertices=None``) or a ``VertexSlot`` of a
    skinned stream."""

    mesh: MeshData
    part: int = 0
    material: Material | PbrMaterial = DEFAULT_MATERIAL
    vertices: VertexSlot | None = None
    shader: Shader = DEFAULT_SUBMESH_SHADER

    def __post_init__(self) -> None:
        if not isinstance(self.mesh, MeshData):
            raise TypeError(f"Submesh.mesh = {self.mesh!r}: expected a MeshData")
        if not 0 <= self.part < len(self.mesh.parts):
            raise ValueError(f"Submesh.part = {self.part!r}: mesh {self.mesh.name!r} has parts "
                             f"0..{len(self.mesh.parts) - 1}")
        if not isinstance(self.material, (Material, PbrMaterial)):
            raise TypeError(f"Submesh.material = {self.material!r}: expected a Material or "
                            "PbrMaterial")
        if isinstance(self.material, PbrMaterial) and self.shader is DEFAULT_SUBMESH_SHADER:
            self.shader = PBR_SUBMESH_SHADER


@dataclass(eq=False)
class _Group:
    shader: Shader
    material: Material | PbrMaterial
    mesh: MeshData
    part: int
    source: VertexSource | None
    rows: np.ndarray  # transform rows of the members
    slots: list[VertexSlot | None] = field(default_factory=list)
    base: int = 0  # first model matrix of the group

    @property
    def instanced(self) -> bool:
        """One instanced command for every member (static, not blended), else one each."""
        return self.source is None and not is_blended(self.material)


class SubmeshRenderer:
    """Groups the world's Submesh components and draws each group with one indirect call."""

    def __init__(self, transforms: Transforms) -> None:
        self.transforms = transforms
        self.groups: list[_Group] = []
        self._generation = -1
        self._watch = Watch(Transform, Submesh)
        self._rows = np.zeros(0, np.intp)
        # each member's bounding sphere in the world (this frame), and the commands written last
        self._centres, self._radii = np.zeros((0, 3)), np.zeros(0)
        self._commands = np.zeros((0, _COMMAND), np.uint32)
        self._gpu: dict[int, dict[str, moderngl.Buffer]] = {}
        # (context, shader, mesh, source) -> (source generation, vertex array)
        self._vaos: dict[tuple[int, ...], tuple[tuple[int, int], moderngl.VertexArray]] = {}
        self._owners = GLOwners()  # meshes, shaders and textures the groups use

    def sync(self) -> None:
        """Regroup after Submesh or Transform components were added or removed."""
        check_world(self.transforms.world, "SubmeshRenderer")
        components = self._watch.current()
        generation = self.transforms.table.generation  # the rows of the transforms moved
        if not self._watch.changed(components) and generation == self._generation:
            return
        self._generation = generation
        table = self.transforms.table
        groups: dict[tuple[int, ...], _Group] = {}
        rows: dict[tuple[int, ...], list[int]] = {}
        for entity, (_transform, sub) in components:
            source = None if sub.vertices is None else sub.vertices.source
            key = (id(sub.shader), id(sub.material), id(sub.mesh), sub.part, id(source))
            if key not in groups:
                groups[key] = _Group(sub.shader, sub.material, sub.mesh, sub.part, source,
                                     np.zeros(0, np.intp))
                rows[key] = []
            groups[key].slots.append(sub.vertices)
            rows[key].append(table.row(entity))
        for key, group in groups.items():
            group.rows = np.array(rows[key], np.intp)
        ordered = state_order(list(groups.values()))
        base = 0
        for group in ordered:
            group.base = base
            base += len(group.rows)
        self.groups = ordered
        self._rows = (np.concatenate([g.rows for g in ordered]) if ordered
                      else np.zeros(0, np.intp))
        self._owners.regrouped(
            owner for g in ordered for owner in (g.mesh, g.shader, *g.material.textures()))

    def prepare(self, ctx: moderngl.Context) -> None:
        """Write the model matrices of this frame and place the members' bounding spheres;
        free what no submesh uses any more."""
        self.sync()
        for owner in self._owners.dropped():
            self._free(ctx, owner)
        count = len(self._rows)
        if not count:
            return
        worlds = self.transforms.table.world[self._rows]
        self._models(ctx, count).write(np.ascontiguousarray(worlds.transpose(0, 2, 1)))
        spheres = [world_spheres(worlds[g.base:g.base + len(g.rows)],
                                 *g.mesh.bounds(skinned=g.source is not None))
                   for g in self.groups]
        self._centres = np.concatenate([centres for centres, _ in spheres])
        self._radii = np.concatenate([radii for _, radii in spheres])

    def _cull(self, ctx: moderngl.Context, view_projection: np.ndarray,
              groups: list[_Group]) -> list[tuple[_Group, int, int]]:
        """Write the draw commands of the members of ``groups`` inside the view (a static
        group's visible runs instanced, a command per other member); (group, first command,
        commands) of each group with any."""
        if not groups:
            return []
        seen = visible(view_projection, self._centres, self._radii)
        rows: list[tuple[int, ...]] = []
        drawn = []
        for group in groups:
            first, size = (int(v) for v in group.mesh.parts[group.part])
            inside = seen[group.base:group.base + len(group.rows)]
            start = len(rows)
            if group.instanced:
                rows.extend((size, int(n), first, 0, group.base + int(s))
                            for s, n in runs(inside))
            else:
                rows.extend((size, 1, first, 0 if slot is None else slot.base, group.base + i)
                            for i, slot in enumerate(group.slots) if inside[i])
            if len(rows) > start:
                drawn.append((group, start, len(rows) - start))
        self._commands = np.array(rows, np.uint32).reshape(-1, _COMMAND)
        if rows:
            self._buffer(ctx, "commands", self._commands.nbytes).write(self._commands)
        return drawn

    def _buffer(self, ctx: moderngl.Context, name: str, size: int) -> moderngl.Buffer:
        buffers = self._gpu.setdefault(id(ctx), {})
        buffer = buffers.get(name)
        if buffer is None or buffer.size < size:
            if buffer is not None:
                buffer.release()
            buffer = buffers[name] = ctx.buffer(reserve=max(size, 64) * 2, dynamic=True)
        return buffer

    def _models(self, ctx: moderngl.Context, count: int) -> moderngl.Buffer:
        """The model matrices' buffer (an instanced mat4 attribute of every vertex array);
        growing it makes the vertex arrays again."""
        buffers = self._gpu.setdefault(id(ctx), {})
        buffer = buffers.get("models")
        if buffer is None or buffer.size < count * 64:
            for key in [k for k in self._vaos if k[0] == id(ctx)]:
                self._vaos.pop(key)[1].release()
            if buffer is not None:
                buffer.release()
            buffer = buffers["models"] = ctx.buffer(reserve=max(count * 2, 16) * 64,
                                                    dynamic=True)
        return buffer

    def _vao(self, ctx: moderngl.Context, group: _Group,
             shader: Shader | None = None) -> moderngl.VertexArray:
        source, shader = group.source, shader or group.shader
        key = (id(ctx), id(shader), id(group.mesh), id(source))
        program = shader.program(ctx)  # a reloaded shader's is new: so is the vertex array
        generation = (0 if source is None else source.generation, id(program))
        cached = self._vaos.get(key)
        if cached is not None and cached[0] == generation:
            return cached[1]
        if cached is not None:
            cached[1].release()
        vertices = group.mesh.vertex_buffer(ctx) if source is None else source.vertex_buffer(ctx)
        require_inputs(shader, program, SUBMESH_INPUTS, "submesh")
        inputs = ("in_position_u", "in_normal_v")
        names = [name for name in inputs if name in program]
        fmt = " ".join("4f" if name in names else "16x" for name in inputs)
        vao = ctx.vertex_array(
            program, [(vertices, fmt, *names),
                      (self._models(ctx, len(self._rows)), "16f/i", "in_model")],
            index_buffer=group.mesh.index_buffer(ctx), index_element_size=4)
        self._vaos[key] = (generation, vao)
        return vao

    def draw(self, ctx: moderngl.Context, view_projection: np.ndarray,
             light: DirectionalLight) -> int:
        """Draw the members inside the view of every group but the blended ones (depth
        tested); returns the number of draw calls."""
        drawn = self._cull(ctx, view_projection,
                           [g for g in self.groups if not is_blended(g.material)])
        for group, first, count in drawn:
            self._draw(ctx, group, view_projection, light, first, count)
        ctx.disable(moderngl.CULL_FACE)
        return len(drawn)

    def blended_draws(self, ctx: moderngl.Context, view_projection: np.ndarray,
                      light: DirectionalLight) -> list[tuple[float, Callable[[], None]]]:
        """(distance from the camera, draw) of every submesh with a blended material, each
        drawn on its own (the caller sorts them back to front)."""
        draws: list[tuple[float, Callable[[], None]]] = []
        drawn = self._cull(ctx, view_projection,
                           [g for g in self.groups if is_blended(g.material)])
        if not drawn:
            return draws
        eye = camera_eye(view_projection)
        for group, first, count in drawn:
            members = self._commands[first:first + count, 4]  # each a model matrix
            centres = self.transforms.table.world[self._rows[members]][:, :3, 3]
            for i, distance in enumerate(eye_distances(centres, eye)):
                def draw(group: _Group = group, command: int = first + i) -> None:
                    self._draw(ctx, group, view_projection, light, command, 1)
                draws.append((float(distance), draw))
        return draws

    def draw_depth(self, ctx: moderngl.Context, view_projection: np.ndarray) -> int:
        """Draw the shadow casters' depth (``casts_shadow``) from the vertex buffers the
        submeshes draw from (a skinned stream as it was skinned this frame)."""
        drawn = self._cull(ctx, view_projection,
                           [g for g in self.groups if casts_shadow(g.material)])
        if not drawn:
            return 0
        program = DEPTH_SUBMESH_SHADER.program(ctx)
        program["u_view_proj"].write(np.ascontiguousarray(view_projection.T, np.float32).tobytes())
        for group, first, count in drawn:
            group.material.bind(ctx, program)
            self._vao(ctx, group, DEPTH_SUBMESH_SHADER).render_indirect(
                self._gpu[id(ctx)]["commands"], moderngl.TRIANGLES, count=count, first=first)
        return len(drawn)

    def _draw(self, ctx: moderngl.Context, group: _Group, view_projection: np.ndarray,
              light: DirectionalLight, first: int, count: int) -> None:
        vao = self._vao(ctx, group)
        program = group.shader.program(ctx)
        program["u_view_proj"].write(np.ascontiguousarray(view_projection.T, np.float32).tobytes())
        apply_material(ctx, program, group.shader, group.material, light,
                       view_projection=view_projection)
        cull_faces(ctx, group.material)
        vao.render_indirect(self._gpu[id(ctx)]["commands"], moderngl.TRIANGLES, count=count,
                            first=first)

    def release(self, ctx: moderngl.Context) -> None:
        """Free the GL objects made for ``ctx``."""
        for key in [k for k in self._vaos if k[0] == id(ctx)]:
            self._vaos.pop(key)[1].release()
        for buffer in self._gpu.pop(id(ctx), {}).values():
            buffer.release()
        for owner in self._owners.everything():
            owner.release(ctx)
        DEPTH_SUBMESH_SHADER.release(ctx)

    def _free(self, ctx: moderngl.Context, owner: MeshData | Shader | Texture) -> None:
        for key in [k for k in self._vaos if k[0] == id(ctx) and id(owner) in k[1:3]]:
            self._vaos.pop(key)[1].release()
        owner.release(ctx)
