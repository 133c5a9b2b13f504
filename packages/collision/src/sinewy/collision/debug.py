"""The debug draw: every collider's sphere, and the subtree spheres of the hierarchy, drawn as
three rings each through the render plugin; ``app.resource(CollisionDebug).enabled = True``.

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
        self._pools: dict[str, list[int]] = {"idle": [], "touching": [], "bounds": []}
        self._materials: dict[str, Any] = {}
        self._model: Any = None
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
        for kind, (centres, radii) in shown.items():
            colour = getattr(settings, kind)
            self._place(app, transforms, kind, colour, centres, radii)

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
               centres: np.ndarray, radii: np.ndarray) -> None:
        from sinewy.render.graphics import GraphicsObject
        from sinewy.render.material import Material
        from sinewy.render.shader import Shader

        if self._model is None:
            self._model = ring_model()
            frag = Path(str(resources.files("sinewy.collision") / "debug.frag"))
            self._shader = Shader("mesh.vert", frag)
        material = self._materials.get(kind)
        if material is None or tuple(material.color) != tuple(colour):
            material = self._materials[kind] = Material(color=colour)
            self._despawn(app, kind)  # their GraphicsObject has the old colour
        pool = self._pools[kind]
        while len(pool) < len(radii):
            pool.append(app.spawn(_render.Transform(), GraphicsObject(
                self._model, material, self._shader)))
        while len(pool) > len(radii):
            app.despawn(pool.pop())
        if not pool:
            return
        transforms.sync()
        table = transforms.table
        rows = np.array([table.row(entity) for entity in pool])
        for prefix in ("", "previous_", "latest_"):  # no interpolation: placed where drawn
            getattr(table, f"{prefix}position")[rows] = centres
            getattr(table, f"{prefix}scale")[rows] = radii[:, None]
            getattr(table, f"{prefix}rotation")[rows] = (0, 0, 0, 1)

    def _despawn(self, app: App, kind: str) -> None:
        pool = self._pools[kind]
        while pool:
            app.despawn(pool.pop())

    def _clear(self, app: App) -> None:
        for kind in self._pools:
            self._despawn(app, kind)
