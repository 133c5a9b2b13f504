"""Where a collider is, over many frames while its sources change: a Transform wins over a
followed table (also one added later), and a followed table's rows may move (a remove and an
add keep its length, not its rows)."""

from __future__ import annotations

import esper
import numpy as np
import pytest
from sinewy.collision.colliders import Collider, Collisions
from sinewy.collision.plugin import CollisionPlugin
from sinewy.core import App
from sinewy.render import Camera2D, RenderPlugin, Transform

pytestmark = pytest.mark.gl


def test_colliders_follow_their_sources_as_they_change() -> None:
    app = App([RenderPlugin(headless=True), CollisionPlugin(follow=["bodies"])], headless=True)
    bodies = app.table("bodies", {"position": ((3,), np.float32)})
    app.spawn(Camera2D())
    rng = np.random.default_rng(5)
    alive: dict[int, np.ndarray] = {}  # the plain model: entity -> where its body is
    transformed: dict[int, Transform] = {}
    for frame in range(90):
        action = "spawn" if frame < 6 else rng.choice(["spawn", "transform", "shuffle", "gone"])
        untransformed = [e for e in alive if e not in transformed]
        if action == "spawn" or not untransformed:
            entity = app.spawn(Collider(0.5))
            alive[entity] = rng.uniform(-10, 10, 3).astype(np.float32)
            bodies.add(entity, position=alive[entity])
        elif action == "transform":  # a body gains a Transform: it wins from now on
            chosen = int(rng.choice(untransformed))
            transformed[chosen] = Transform(position=rng.uniform(-10, 10, 3))
            with app.use_world():
                esper.add_component(chosen, transformed[chosen])
        elif action == "shuffle":  # its row moves (swap-remove, then last): same length
            chosen = int(rng.choice(untransformed))
            bodies.remove(chosen)
            bodies.add(chosen, position=alive[chosen])
        else:  # a body goes: its table row is swap-removed
            gone = int(rng.choice(list(alive)))
            app.despawn(gone)
            del alive[gone]
            transformed.pop(gone, None)
        for e in alive:
            alive[e] = alive[e] + np.float32(0.25)
            bodies.position[bodies.row(e)] = alive[e]
        app.update()
        table = app.resource(Collisions).table
        for e in alive:
            expected = transformed[e].position if e in transformed else alive[e]
            np.testing.assert_allclose(table.position[table.row(e)], expected, atol=1e-5)
    assert transformed and len(alive) > 8

