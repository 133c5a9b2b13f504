"""CollisionPlugin: the ``Collisions`` and ``CollisionDebug`` resources and their systems."""

from __future__ import annotations

from collections.abc import Iterable

from sinewy.collision.colliders import Collisions
from sinewy.collision.debug import CollisionDebug, DebugDraw
from sinewy.collision.world import MeshColliders, mesh_collision_system
from sinewy.core.app import App, Order, Stage
from sinewy.core.columns import Table
from sinewy.core.plugin import Plugin, hookimpl


def collision_system(app: App) -> None:
    """COLLISION: place every collider, find the overlapping pairs, send the events."""
    app.resource(Collisions).update()


class CollisionPlugin(Plugin):
    """Sphere colliders for an App: ``Collider`` components are tested each frame in the
    COLLISION stage. ``follow``: tables (or names of App tables) whose ``position`` column
    places the colliders of their entities (see ``Collisions.follow``); ``stay_events=False``
    sends only enter and exit events; ``debug=True`` starts with the debug draw on
    (``app.resource(CollisionDebug).enabled`` toggles it)."""

    name = "collision"
    distribution = "sinewy-collision"

    def __init__(
        self, *, follow: Iterable[Table | str] = (), stay_events: bool = True,
        debug: bool = False,
    ) -> None:
        self.follow = tuple(follow)
        self.stay_events = stay_events
        self.debug = debug

    @hookimpl
    def sinewy_build(self, app: App) -> None:
        collisions = Collisions(app, stay_events=self.stay_events)
        for table in self.follow:
            collisions.follow(app.table(table) if isinstance(table, str) else table)
        app.insert_resource(collisions)
        app.insert_resource(CollisionDebug(enabled=self.debug))
        app.add_system(collision_system, Stage.COLLISION)
        app.insert_resource(MeshColliders(app))  # spheres against static meshes, after them
        app.add_system(mesh_collision_system, Stage.COLLISION, order=Order.LATE)
        app.add_system(DebugDraw().draw, Stage.RENDER, order=Order.LATE)  # before the draw
