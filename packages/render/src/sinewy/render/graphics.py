"""Graphics objects (a model with its shader, material and uniforms) and their instanced drawing.

Objects that share shader, material and model are drawn instanced, one call per run of them
inside the view (frustum culling by bounding spheres); their world matrices go to one storage
buffer written once per frame. An object with its own uniforms is drawn on its own.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import moderngl
import numpy as np
from sinewy.core.store import Watch, check_world
from sinewy.render.culling import runs, visible, world_spheres
from sinewy.render.material import WHITE, Material, Texture
from sinewy.render.model import Model
from sinewy.render.pbr import (
    DEPTH_MESH_SHADER,
    FLAT_NORMAL,
    PBR_MESH_SHADER,
    PbrMaterial,
    casts_shadow,
)
from sinewy.render.shader import Shader, ShaderError, mesh_shader, require_inputs
from sinewy.render.shadows import SHADOW_UNIT
from sinewy.render.transform import Transform, Transforms

if TYPE_CHECKING:
    from sinewy.core.app import App

DEFAULT_MESH_SHADER = mesh_shader()
MESH_INPUTS = ("u_view_proj", "u_base")  # what MeshRenderer sets on every mesh shader
DEFAULT_MATERIAL = Material()


@dataclass(eq=False)
class GraphicsObject:
    """Component: draw ``model`` with ``shader`` and ``material`` at the entity's Transform
    (the default shader is the lit mesh shader, the PBR one for a ``PbrMaterial``).
    ``uniforms`` are extra values for this object's shader.

    Objects are grouped when components are added or removed: to change an object's model,
    material or shader (or hide it), replace or remove the component.
    """

    model: Model
    material: Material | PbrMaterial = DEFAULT_MATERIAL
    shader: Shader = DEFAULT_MESH_SHADER
    uniforms: dict[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name, kinds in (("model", (Model,)), ("material", (Material, PbrMaterial)),
                            ("shader", (Shader,))):
            value = getattr(self, name)
            if not isinstance(value, kinds):
                raise TypeError(f"GraphicsObject.{name} = {value!r}: expected a "
                                f"{' or '.join(kind.__name__ for kind in kinds)}")
        if isinstance(self.material, PbrMaterial) and self.shader is DEFAULT_MESH_SHADER:
            self.shader = PBR_MESH_SHADER


@dataclass
class DirectionalLight:
    """Resource: one directional light (``direction`` it travels, world space) plus ambient."""

    direction: tuple[float, float, float] = (-0.4, -1.0, -0.6)
    color: tuple[float, float, float] = (0.9, 0.9, 0.9)
    ambient: tuple[float, float, float] = (0.15, 0.15, 0.15)

    def unit_direction(self) -> np.ndarray:
        """``direction`` normalised."""
        vector = np.asarray(self.direction, np.float32)
        length = float(np.linalg.norm(vector))
        if length < 1e-8:
            raise ValueError(f"DirectionalLight.direction {self.direction!r}: expected non-zero")
        return vector / length


@dataclass(eq=False)
class _Group:
    shader: Shader
    material: Material
    model: Model
    uniforms: dict[str, object]
    rows: np.ndarray  # rows of the members in the transform table
    base: int = 0


def _set_uniform(program: moderngl.Program, shader: Shader, name: str, value: object) -> None:
    if name not in program:
        raise ShaderError(
            f"uniform {name!r} is not an active uniform of {shader.vertex_label} + "
            f"{shader.fragment_label}"
        )
    uniform = program[name]
    if isinstance(value, np.ndarray) and value.shape in ((4, 4), (3, 3)):
        uniform.write(np.ascontiguousarray(value.T, np.float32).tobytes())
    else:
        uniform.value = value.tolist() if isinstance(value, np.ndarray) else value


class GLOwners:
    """What a renderer's groups use that holds GL objects (models, meshes, shaders, textures):
    ``regrouped(owners)`` after each regrouping; ``dropped()`` yields those no group uses any
    more (free them), ``everything()`` all of them (at release)."""

    def __init__(self) -> None:
        self._used: dict[int, Any] = {}
        self._unused: dict[int, Any] = {}

    def regrouped(self, owners: Iterable[Any]) -> None:
        """Record the owners the new groups use (``None`` entries are skipped)."""
        used = {id(owner): owner for owner in owners if owner is not None}
        self._unused.update((key, owner) for key, owner in self._used.items() if key not in used)
        for key in used:
            self._unused.pop(key, None)
        self._used = used

    def dropped(self) -> Iterator[Any]:
        """The owners no group uses since the last regrouping, each once."""
        while self._unused:
            yield self._unused.popitem()[1]

    def everything(self) -> list[Any]:
        """Every owner recorded and not yet dropped."""
        return [*self._used.values(), *self._unused.values()]


def camera_eye(view_projection: np.ndarray) -> tuple[float, float, float, float]:
    """The camera's world position ``(x, y, z, 1)`` of a perspective ``view_projection``, or
    the unit direction towards it ``(x, y, z, 0)`` of an orthographic one: the point the
    projection sends to w = 0 (``inverse(VP) @ (0, 0, 1, 0)``)."""
    eye = np.linalg.solve(np.asarray(view_projection, np.float64), [0.0, 0.0, 1.0, 0.0])
    if abs(eye[3]) > 1e-9 * max(np.abs(eye[:3]).max(), 1e-30):
        return (*(float(v) for v in eye[:3] / eye[3]), 1.0)
    toward = -eye[:3] / max(float(np.linalg.norm(eye[:3])), 1e-30)
    return (*(float(v) for v in toward), 0.0)


def apply_material(ctx: moderngl.Context, program: moderngl.Program, shader: Shader,
                   material: Material | PbrMaterial, light: DirectionalLight,
                   uniforms: dict[str, object] | None = None,
                   view_projection: np.ndarray | None = None) -> None:
    """Set the lit-mesh uniforms a program declares (colour, texture on unit 0, emissive,
    metallic, roughness, the light, the camera's ``u_eye`` from ``view_projection``; a
    ``PbrMaterial`` binds its own) and the material's and the object's own uniforms (those must
    exist)."""
    if "u_eye" in program and view_projection is not None:
        program["u_eye"].value = camera_eye(view_projection)
    if isinstance(material, PbrMaterial):
        material.bind(ctx, program)
        if "u_shadow_atlas" in program:
            program["u_shadow_atlas"].value = SHADOW_UNIT
        for name, value in {**material.uniforms, **(uniforms or {})}.items():
            _set_uniform(program, shader, name, value)
        return
    for name, value in (
        ("u_color", material.color),
        ("u_emissive", material.emissive),
        ("u_metallic", material.metallic),
        ("u_roughness", material.roughness),
        ("u_light_direction", tuple(float(v) for v in light.unit_direction())),
        ("u_light_color", light.color),
        ("u_ambient", light.ambient),
    ):
        if name in program:
            program[name].value = value
    if "u_texture" in program:
        (material.texture or WHITE).texture(ctx).use(0)
        program["u_texture"].value = 0
    for name, value in {**material.uniforms, **(uniforms or {})}.items():
        _set_uniform(program, shader, name, value)


def is_blended(material: Material | PbrMaterial) -> bool:
    """True for a material drawn after the opaque ones, back to front."""
    return isinstance(material, PbrMaterial) and material.blended


def cull_faces(ctx: moderngl.Context, material: Material | PbrMaterial) -> None:
    """Cull back faces for a single-sided ``PbrMaterial`` (glTF's rule), else draw both."""
    if isinstance(material, PbrMaterial) and not material.double_sided:
        ctx.enable(moderngl.CULL_FACE)
    else:
        ctx.disable(moderngl.CULL_FACE)


def eye_distances(points: np.ndarray, eye: tuple[float, float, float, float]) -> np.ndarray:
    """Distances of world ``points`` (N, 3) from ``camera_eye``'s eye (a position, or for an
    orthographic camera the direction towards it: then the depth along it)."""
    position = np.asarray(eye[:3], np.float64)
    if eye[3] > 0.5:
        return np.linalg.norm(points - position, axis=1)
    return -(points @ position)


class MeshRenderer:
    """Groups the world's GraphicsObjects and draws them instanced."""

    def __init__(self, transforms: Transforms) -> None:
        self.transforms = transforms
        self.groups: list[_Group] = []
        self._generation = -1
        self._watch = Watch(Transform, GraphicsObject)
        self._rows = np.zeros(0, np.intp)  # transform rows of every drawn object, group by group
        self._centres, self._radii = np.zeros((0, 3)), np.zeros(0)  # bounding spheres, world
        self._gpu: dict[int, tuple[moderngl.Context, moderngl.Buffer]] = {}
        # (context, shader, model) -> vertex array
        self._vaos: dict[tuple[int, int, int, int], moderngl.VertexArray] = {}
        # the models, shaders and textures the groups use: the next prepare() frees those that
        # no group uses any more
        self._owners = GLOwners()

    def sync(self) -> None:
        """Regroup after GraphicsObjects or Transforms were added or removed."""
        check_world(self.transforms.world, "MeshRenderer")
        components = self._watch.current()
        generation = self.transforms.table.generation  # the rows of the transforms moved
        if not self._watch.changed(components) and generation == self._generation:
            return
        self._generation = generation
        table = self.transforms.table
        shared: dict[tuple[int, int, int], list[int]] = {}
        keys: dict[tuple[int, int, int], tuple[Shader, Material, Model]] = {}
        single: list[_Group] = []
        for entity, (_transform, graphics) in components:
            row = table.row(entity)
            if graphics.uniforms:
                single.append(
                    _Group(graphics.shader, graphics.material, graphics.model, graphics.uniforms,
                           np.array([row], np.intp))
                )
                continue
            key = (id(graphics.shader), id(graphics.material), id(graphics.model))
            shared.setdefault(key, []).append(row)
            keys[key] = (graphics.shader, graphics.material, graphics.model)
        groups = [
            _Group(*keys[key], {}, np.array(rows, np.intp)) for key, rows in shared.items()
        ] + single
        groups = state_order(groups)
        self._owners.regrouped(
            owner for g in groups for owner in (g.model, g.shader, *g.material.textures()))
        base = 0
        for group in groups:
            group.base = base
            base += len(group.rows)
        self.groups = groups
        self._rows = np.concatenate([g.rows for g in groups]) if groups else np.zeros(0, np.intp)

    def prepare(self, ctx: moderngl.Context) -> None:
        """Write every drawn object's world matrix (transposed for GLSL) to the storage buffer;
        free the GL objects of models, shaders and textures no object uses any more."""
        self.sync()
        for owner in self._owners.dropped():
            self._free(ctx, owner)
        count = len(self._rows)
        if not count:
            return
        worlds = self.transforms.table.world[self._rows]
        storage = self._storage(ctx, count)
        storage.write(np.ascontiguousarray(worlds.transpose(0, 2, 1)))
        spheres = [world_spheres(worlds[g.base:g.base + len(g.rows)], *g.model.sphere)
                   for g in self.groups]
        self._centres = np.concatenate([centres for centres, _ in spheres])
        self._radii = np.concatenate([radii for _, radii in spheres])

    def _visible_runs(self, view_projection: np.ndarray, group: _Group) -> np.ndarray:
        """(first row in the storage buffer, rows) of each run of the group's members inside
        the view."""
        end = group.base + len(group.rows)
        inside = visible(view_projection, self._centres[group.base:end],
                         self._radii[group.base:end])
        found = runs(inside)
        found[:, 0] += group.base
        return found

    def _storage(self, ctx: moderngl.Context, count: int) -> moderngl.Buffer:
        cached = self._gpu.get(id(ctx))
        needed = max(count, 1) * 64
        if cached is None or cached[0] is not ctx or cached[1].size < needed:
            if cached is not None and cached[0] is ctx:
                cached[1].release()
            cached = (ctx, ctx.buffer(reserve=max(needed, 2 * count * 64), dynamic=True))
            self._gpu[id(ctx)] = cached
        return cached[1]

    def _vao(
        self, ctx: moderngl.Context, shader: Shader, program: moderngl.Program, model: Model
    ) -> moderngl.VertexArray:
        key = (id(ctx), id(shader), id(model), id(program))  # a reloaded shader: a new program
        vao = self._vaos.get(key)
        if vao is None:
            require_inputs(shader, program, MESH_INPUTS, "mesh")
            vbo, ibo = model.buffers(ctx)
            fmt, names = model.vertex_format(program)
            missing = [
                name for name in program
                if name.startswith("in_") and isinstance(program[name], moderngl.Attribute)
                and name not in names
            ]
            if missing:
                raise ShaderError(
                    f"model {model.name!r} has no attribute for shader inputs {missing} "
                    f"(it has {list(model.layout)})"
                )
            vao = ctx.vertex_array(program, [(vbo, fmt, *names)], index_buffer=ibo)
            self._vaos[key] = vao
        return vao

    def draw(
        self, ctx: moderngl.Context, view_projection: np.ndarray, light: DirectionalLight
    ) -> int:
        """Draw every group but the blended ones with depth testing; returns the number of draw
        calls."""
        if not self.groups:
            return 0
        self._storage(ctx, len(self._rows)).bind_to_storage_buffer(1)
        calls = 0
        for group in self.groups:
            if not is_blended(group.material):
                calls += self._draw(ctx, group, view_projection, light,
                                    self._visible_runs(view_projection, group))
        ctx.disable(moderngl.CULL_FACE)
        return calls

    def blended_draws(self, ctx: moderngl.Context, view_projection: np.ndarray,
                      light: DirectionalLight) -> list[tuple[float, Callable[[], None]]]:
        """(distance from the camera, draw) of every object with a blended material, each
        drawn on its own (the caller sorts them back to front)."""
        draws: list[tuple[float, Callable[[], None]]] = []
        groups = [g for g in self.groups if is_blended(g.material)]
        if not groups:
            return draws
        storage = self._storage(ctx, len(self._rows))
        eye = camera_eye(view_projection)
        for group in groups:
            members = np.concatenate([np.arange(base, base + count) for base, count
                                      in self._visible_runs(view_projection, group)] + [[]])
            members = members.astype(np.intp)
            centres = self.transforms.table.world[self._rows[members]][:, :3, 3]
            for member, distance in zip(members, eye_distances(centres, eye), strict=True):
                def draw(group: _Group = group, base: int = int(member)) -> None:
                    storage.bind_to_storage_buffer(1)
                    self._draw(ctx, group, view_projection, light, np.array([[base, 1]]))
                draws.append((float(distance), draw))
        return draws

    def draw_depth(self, ctx: moderngl.Context, view_projection: np.ndarray) -> int:
        """Draw the shadow casters' depth (``casts_shadow``) for the shadow pass."""
        casters = [g for g in self.groups if casts_shadow(g.material)]
        if not casters:
            return 0
        self._storage(ctx, len(self._rows)).bind_to_storage_buffer(1)
        program = DEPTH_MESH_SHADER.program(ctx)
        program["u_view_proj"].write(np.ascontiguousarray(view_projection.T, np.float32).tobytes())
        calls = 0
        for group in casters:
            group.material.bind(ctx, program)
            vao = self._vao(ctx, DEPTH_MESH_SHADER, program, group.model)
            for base, count in self._visible_runs(view_projection, group):
                program["u_base"].value = int(base)
                vao.render(instances=int(count))
                calls += 1
        return calls

    def _draw(self, ctx: moderngl.Context, group: _Group, view_projection: np.ndarray,
              light: DirectionalLight, drawn: np.ndarray) -> int:
        """Draw the ``drawn`` runs (first storage row, rows) of ``group``; returns the draw
        calls."""
        if not len(drawn):
            return 0
        program = group.shader.program(ctx)
        vao = self._vao(ctx, group.shader, program, group.model)
        program["u_view_proj"].write(np.ascontiguousarray(view_projection.T, np.float32).tobytes())
        apply_material(ctx, program, group.shader, group.material, light, group.uniforms,
                       view_projection)
        cull_faces(ctx, group.material)
        base = program["u_base"]
        for first, count in drawn.tolist():
            base.value = first
            vao.render(instances=count)
        return len(drawn)

    def release(self, ctx: moderngl.Context) -> None:
        """Free the GL objects made for ``ctx``."""
        for key in [k for k in self._vaos if k[0] == id(ctx)]:
            self._vaos.pop(key).release()
        cached = self._gpu.pop(id(ctx), None)
        if cached is not None:
            cached[1].release()
        for owner in self._owners.everything():
            owner.release(ctx)
        for shared in (WHITE, FLAT_NORMAL, DEPTH_MESH_SHADER):
            shared.release(ctx)

    def _free(self, ctx: moderngl.Context, owner: Model | Shader | Texture) -> None:
        """Free ``owner``'s GL objects in ``ctx`` and the vertex arrays made with them."""
        for key in [k for k in self._vaos if k[0] == id(ctx) and id(owner) in k[1:]]:
            self._vaos.pop(key).release()
        owner.release(ctx)


class GameObject:
    """An entity with a Transform and a GraphicsObject, made in ``app``'s world: game code places
    models without touching OpenGL. ``parent`` (a GameObject or Transform) nests it."""

    def __init__(
        self,
        app: App,
        model: Model,
        material: Material | None = None,
        *,
        shader: Shader | None = None,
        position: Sequence[float] = (0.0, 0.0, 0.0),
        rotation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
        scale: Sequence[float] | float = 1.0,
        parent: GameObject | Transform | None = None,
        uniforms: dict[str, object] | None = None,
    ) -> None:
        self.transform = Transform(position, rotation, scale)
        self.graphics = GraphicsObject(
            model, material or DEFAULT_MATERIAL, shader or DEFAULT_MESH_SHADER, dict(uniforms or {})
        )
        if parent is not None:
            (parent.transform if isinstance(parent, GameObject) else parent).add_child(
                self.transform
            )
        self.entity = app.spawn(self.transform, self.graphics)


def state_order(groups: list) -> list:
    """``groups`` (each with a ``shader`` and a ``material``) sorted by shader, then material,
    for the fewest state changes, each ranked where it first appears: the order follows the
    entities' and is the same in every run (memory addresses differ run to run, and would
    reorder draws that meet at equal depth, so a replay's frames would differ)."""
    rank: dict[int, int] = {}
    for group in groups:
        rank.setdefault(id(group.shader), len(rank))
        rank.setdefault(id(group.material), len(rank))
    return sorted(groups, key=lambda g: (rank[id(g.shader)], rank[id(g.material)]))
