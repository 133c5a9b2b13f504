"""CollisionPlugin: the ``Collisions`` and ``CollisionDebug`` resources and their systems."""

from __future__ import annotations

from sinewy.collision import __version__
from sinewy.collision.colliders import Collisions
from sinewy.collision.debug import CollisionDebug, DebugDraw
from sinewy.core.app import App, Plugin, Stage, hookimpl

BEFORE_RENDER = 99  # the render system runs at order 100 of the RENDER stage


def collision_system(app: App) -> None:
    """COLLISION: place every collider, find the overlapping pairs, send the events."""
    app.resource(Collisions).update()


class CollisionPlugin(Plugin):
    """Sphere colliders for an App: ``Collider`` components are tested each frame in the
    COLLISION stage. ``stay_events=False`` sends only enter and exit events; ``debug=True``
    starts with the debug draw on (``app.resource(CollisionDebug).enabled`` toggles it)."""

    name = "collision"
    version = __version__
    distribution = "sinewy-collision"

    def __init__(self, *, stay_events: bool = True, debug: bool = False) -> None:
        self.stay_events = stay_events
        self.debug = debug

    @hookimpl
    def sinewy_build(self, app: App) -> None:
        app.insert_resource(Collisions(app, stay_events=self.stay_events))
        app.insert_resource(CollisionDebug(enabled=self.debug))
        app.add_system(collision_system, Stage.COLLISION)
        app.add_system(DebugDraw().draw, Stage.RENDER, order=BEFORE_RENDER)
