"""The debug draw: every collider's sphere, and the subtree spheres of the hierarchy, drawn as
three rings each through the render plugin; the top levels of each mesh collider's BVH as wire
boxes, the capsules a game lists (``CollisionDebug.capsules``) as rings at their ends and around
their length, and the sphere-mesh contacts as small rings; ``app.resource(CollisionDebug).enabled
= True``.

Runs in RENDER just before the render system, where the render plugin is in the App (without it
the flag does nothing). The spheres are drawn where the frame draws their entities: from the
world matrices interpolated by ``app.time.alpha``. The ring entities are pooled (one per sphere
shown, by colour); turning the draw off despawns them.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from sinewy.collision import _render
from sinewy.collision._arrays import take
from sinewy.collision.colliders import Collisions
from sinewy.collision.hierarchy import Spheres
from sinewy.collision.world import MeshColliders

if TYPE_CHECKING:
    from sinewy.core.app import App

RING_SEGMENTS = 48
TUBE_SIDES = 4
TUBE = 0.015  # ring thickness, as a fraction of the radius


@dataclass
class CollisionDebug:
    """Resource: whether to draw the collision spheres, and in which colours (RGBA)."""

    enabled: bool = False
    hierarchy: bool = True  # also the spheres that enclose each collider's children
    idle: tuple[float, float, float, float] = (0.2, 0.9, 0.3, 1.0)
    touching: tuple[float, float, float, float] = (1.0, 0.15, 0.1, 1.0)
    bounds: tuple[float, float, float, float] = (0.3, 0.5, 1.0, 1.0)
    bvh: tuple[float, float, float, float] = (1.0, 0.7, 0.1, 1.0)
    capsule: tuple[float, float, float, float] = (0.2, 0.9, 0.9, 1.0)
    contact: tuple[float, float, float, float] = (1.0, 0.2, 0.9, 1.0)
    bvh_levels: int = 3  # the BVH levels drawn from the root (level k has up to 2^k boxes)
    contact_size: float = 0.1  # the contact rings' radius
    #: (starts, ends, radius) of capsules to draw this frame, e.g. ``chars.segments()`` and
    #: ``chars.radius`` of a ``CharacterControllers``; None draws none
    capsules: tuple[Any, Any, float] | None = None


def box_model() -> Any:
    """The twelve edges of the cube of corners +-1 as thin bars, a render ``Model``."""
    from sinewy.render.model import Model

    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    edges = [(i, j) for i in range(8) for j in range(i + 1, 8)
             if np.abs(corners[i] - corners[j]).sum() == 2]
    bar = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    faces = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                      [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    positions, indices = [], []
    for k, (i, j) in enumerate(edges):
        middle, half = (corners[i] + corners[j]) / 2, np.abs(corners[j] - corners[i]) / 2
        positions.append(middle + bar * np.maximum(half, 2 * TUBE))
        indices.append(faces + 8 * k)
    p = np.concatenate(positions)
    return Model({"position": p, "normal": p, "uv": np.zeros((len(p), 2))},
                 np.concatenate(indices).reshape(-1).astype(np.uint32),
                 name="collision-debug-boxes")


def ring_model() -> Any:
    """Three orthogonal rings of unit radius, thin tubes, as a render ``Model``."""
    from sinewy.render.model import Model

    u = np.linspace(0, 2 * np.pi, RING_SEGMENTS, endpoint=False)
    v = np.linspace(0, 2 * np.pi, TUBE_SIDES, endpoint=False)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    radial = 1 + TUBE * np.cos(vv)
    ring = np.stack([radial * np.cos(uu), radial * np.sin(uu), TUBE * np.sin(vv)], -1)
    ring = ring.reshape(-1, 3)
    a = np.arange(RING_SEGMENTS)[:, None] * TUBE_SIDES
    b = (np.arange(RING_SEGMENTS)[:, None] + 1) % RING_SEGMENTS * TUBE_SIDES
    s, t = np.arange(TUBE_SIDES)[None, :], (np.arange(TUBE_SIDES)[None, :] + 1) % TUBE_SIDES
    quads = np.stack([a + s, b + s, b + t, a + s, b + t, a + t], -1).reshape(-1)
    positions = np.concatenate([ring, ring[:, [2, 0, 1]], ring[:, [1, 2, 0]]])
    indices = np.concatenate([quads + k * len(ring) for k in range(3)])
    return Model({"position": positions, "normal": positions, "uv": np.zeros((len(positions), 2))},
                 indices.astype(np.uint32), name="collision-debug-rings")


class DebugDraw:
    """The pooled ring entities of the debug draw (made on first use)."""

    def __init__(self) -> None:
        self._pools: dict[str, list[int]] = {kind: [] for kind in (
            "idle", "touching", "bounds", "bvh", "capsule", "contact")}
        self._materials: dict[str, Any] = {}
        self._models: dict[str, Any] = {}
        self._shader: Any = None

    def draw(self, app: App) -> None:
        """RENDER, before the render system: place the rings, or despawn them when off."""
        transforms = _render.transforms(app)
        if transforms is None:
            return
        collisions = app.resource(Collisions)
        collisions.observe(transforms)
        settings = app.resource(CollisionDebug)
        if not settings.enabled:
            self._clear(app)
            return
        transforms.update(app.time.alpha)  # the world matrices the frame will draw
        shown = self._spheres(collisions, transforms, settings)
        shown |= _mesh_shapes(app, settings)
        for kind, (centres, scales) in shown.items():
            colour = getattr(settings, kind)
            scales = np.asarray(scales, np.float32)
            scales = np.broadcast_to(scales[:, None] if scales.ndim == 1 else scales,
                                     (len(scales), 3))
            self._place(app, transforms, kind, colour, centres, scales)

    def _spheres(self, collisions: Collisions, transforms: Any,
                 settings: CollisionDebug) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        table = collisions.table
        centres, radii = table.position.copy(), table.radius.copy()
        for source, column, ours, theirs in collisions._sources:
            if column is None:  # Transform-placed: where the frame draws it
                rows = slice(None) if ours is None else ours
                world = take(source.world, theirs)
                centres[rows] = np.einsum("nij,nj->ni", world[:, :3, :3], table.center[rows]) \
                    + world[:, :3, 3]
        touching = np.isin(table.entities, collisions.pairs)
        shown = {"idle": (centres[~touching], radii[~touching]),
                 "touching": (centres[touching], radii[touching])}
        tree = collisions.hierarchy
        if settings.hierarchy and not tree.flat and len(tree.rows) == len(table):
            rows = tree.rows
            sub = tree.subtree(Spheres(centres[rows], radii[rows], table.layer[rows],
                                       table.mask[rows]))
            parents = np.flatnonzero(tree.child_count)
            shown["bounds"] = (sub.centres[parents], sub.radii[parents])
        else:
            shown["bounds"] = (np.zeros((0, 3)), np.zeros(0))
        return shown

    def _place(self, app: App, transforms: Any, kind: str, colour: tuple[float, ...],
               centres: np.ndarray, scales: np.ndarray) -> None:
        from sinewy.render.graphics import GraphicsObject
        from sinewy.render.material import Material
        from sinewy.render.shader import Shader

        if self._shader is None:
            frag = Path(str(resources.files("sinewy.collision") / "debug.frag"))
            self._shader = Shader("mesh.vert", frag)
        model = self._models.get(kind)
        if model is None:
            model = self._models[kind] = box_model() if kind == "bvh" else ring_model()
        material = self._materials.get(kind)
        if material is None or tuple(material.color) != tuple(colour):
            material = self._materials[kind] = Material(color=colour)
            self._despawn(app, kind)  # their GraphicsObject has the old colour
        pool = self._pools[kind]
        while len(pool) < len(scales):
            pool.append(app.spawn(_render.Transform(), GraphicsObject(
                model, material, self._shader)))
        while len(pool) > len(scales):
            app.despawn(pool.pop())
        if not pool:
            return
        transforms.sync()
        table = transforms.table
        rows = np.array([table.row(entity) for entity in pool])
        for prefix in ("", "previous_", "latest_"):  # no interpolation: placed where drawn
            getattr(table, f"{prefix}position")[rows] = centres
            getattr(table, f"{prefix}scale")[rows] = scales
            getattr(table, f"{prefix}rotation")[rows] = (0, 0, 0, 1)

    def _despawn(self, app: App, kind: str) -> None:
        pool = self._pools[kind]
        while pool:
            app.despawn(pool.pop())

    def _clear(self, app: App) -> None:
        for kind in self._pools:
            self._despawn(app, kind)


def _mesh_shapes(app: App, settings: CollisionDebug) -> dict[str, tuple[np.ndarray, Any]]:
    """The BVH boxes of the mesh colliders' top levels, the listed capsules (end spheres and a
    ring stretched over the length, for an upright capsule) and the shape-mesh contacts:
    (centres, scales) per kind."""
    empty = (np.zeros((0, 3)), np.zeros((0, 3)))
    shown = {"bvh": empty, "capsule": empty, "contact": empty}
    if not app.has_resource(MeshColliders):
        return shown
    meshes = app.resource(MeshColliders)
    boxes = []
    for _, collider in meshes.colliders():
        nodes = collider.mesh.nodes
        level, rows = np.zeros(1, np.int64), []
        for _ in range(settings.bvh_levels):
            rows.append(level)
            inner = level[nodes["count"][level] == 0]
            level = np.concatenate([nodes["first"][inner], nodes["first"][inner] + 1]).astype(
                np.int64)
        picked = nodes[np.concatenate(rows)]
        boxes.append(((picked["low"] + picked["high"]) / 2, (picked["high"] - picked["low"]) / 2))
    if boxes:
        shown["bvh"] = tuple(np.concatenate(part) for part in zip(*boxes, strict=True))
    if settings.capsules is not None:
        starts, ends, radius = settings.capsules
        starts, ends = np.asarray(starts, float), np.asarray(ends, float)
        middle, half = (starts + ends) / 2, np.linalg.norm(ends - starts, axis=1) / 2
        r = np.full(len(starts), float(radius))
        stretched = np.stack([r, half + r, r], 1)
        shown["capsule"] = (np.concatenate([starts, ends, middle]),
                            np.concatenate([np.repeat(r[:, None], 3, 1)] * 2 + [stretched]))
    if len(meshes.pairs):
        shown["contact"] = (meshes.point, np.full((len(meshes.point), 3),
                                                  settings.contact_size))
    return shown
