"""Shared by the collision tests: an event log, a brute-force overlap reference, an App whose
colliders follow a ``bodies`` table."""

from __future__ import annotations

import numpy as np
from sinewy.collision.colliders import Collider, CollisionEnter, CollisionExit, CollisionStay
from sinewy.collision.plugin import CollisionPlugin
from sinewy.core.app import App, Stage

BODY = {"position": ((3,), np.float32), "velocity": ((3,), np.float32)}


class EventLog:
    """Records, per frame, the sets of pairs of each event kind (read in ANIMATION)."""

    def __init__(self, app: App) -> None:
        self.frames: list[dict[str, set[tuple[int, int]]]] = []
        app.add_system(self._read, Stage.ANIMATION)

    def _read(self, app: App) -> None:
        self.frames.append({
            kind.__name__: {(e.a, e.b) for e in app.read(kind)}
            for kind in (CollisionEnter, CollisionStay, CollisionExit)
        })


def brute_overlaps(entities, centres, radii, layers=None, masks=None) -> set[tuple[int, int]]:
    """Overlapping pairs (smaller entity first) by testing every pair, in float64."""
    found = set()
    c = np.asarray(centres, np.float64)
    r = np.asarray(radii, np.float64)
    for i in range(len(entities)):
        for j in range(i + 1, len(entities)):
            if ((c[i] - c[j]) ** 2).sum() > (r[i] + r[j]) ** 2:
                continue
            if layers is not None and not (layers[i] & masks[j] and layers[j] & masks[i]):
                continue
            found.add((min(entities[i], entities[j]), max(entities[i], entities[j])))
    return found


def place(app: App, bodies, radius: float, position=(0, 0, 0), **collider) -> int:
    """A new entity with a Collider of ``radius``, at ``position`` in ``bodies``."""
    entity = app.spawn(Collider(radius, **collider))
    bodies.add(entity, position=position)
    return entity


def bodies_app() -> tuple[App, object, EventLog]:
    """(app, bodies table, log): an App with the collision plugin following ``bodies``."""
    app = App(headless=True)
    bodies = app.table("bodies", BODY)
    app.add_plugin(CollisionPlugin(follow=["bodies"]))

    def move(app: App) -> None:
        # [:] keeps the column: core Table has no __setattr__, so `bodies.position += v` would
        # shadow the column with a view that goes stale at the next add (reported to core)
        bodies.position += bodies.velocity * np.float32(app.time.fixed_dt)

    app.add_system(move, Stage.UPDATE)
    return app, bodies, EventLog(app)
