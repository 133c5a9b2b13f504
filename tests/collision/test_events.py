"""Enter / stay / exit events over many frames as colliders come and go; queries; layers."""

from __future__ import annotations

import esper
import numpy as np
import pytest
from collision_support import brute_overlaps, place
from sinewy.collision.colliders import ALL, Collider, ColliderError, CollisionEnter, Collisions


def spawn_body(app, bodies, rng, radius=None):
    radius = float(rng.uniform(0.3, 1.0)) if radius is None else radius
    entity = app.spawn(Collider(radius))
    bodies.add(entity, position=rng.uniform(-4, 4, 3), velocity=rng.normal(0, 2, 3))
    return entity


def test_events_follow_the_pairs_as_bodies_move_come_and_go(bodies_app) -> None:
    app, bodies, log = bodies_app
    rng = np.random.default_rng(7)
    for _ in range(25):
        spawn_body(app, bodies, rng)
    previous: set[tuple[int, int]] = set()
    for frame in range(60):
        if frame % 7 == 3:  # a new body
            spawn_body(app, bodies, rng)
        if frame % 11 == 5:  # a body leaves: app.despawn
            app.despawn(int(bodies.entities[0]))
        if frame % 13 == 8:  # a body loses its collider but stays in the table
            with app.use_world():
                entity = int(bodies.entities[-1])
                esper.remove_component(entity, Collider)
            bodies.remove(entity)
        app.update()
        with app.use_world():
            colliders = dict(esper.get_component(Collider))
        rows = [bodies.row(e) for e in colliders]
        now = brute_overlaps(list(colliders), bodies.position[rows],
                             [colliders[e].radius for e in colliders])
        got = log.frames[-1]
        assert got["CollisionEnter"] == now - previous, frame
        assert got["CollisionExit"] == previous - now, frame
        assert got["CollisionStay"] == now & previous, frame
        assert {tuple(p) for p in app.resource(Collisions).pairs.tolist()} == now
        previous = now
    assert sum(len(f["CollisionEnter"]) for f in log.frames) > 10
    assert sum(len(f["CollisionExit"]) for f in log.frames) > 10


def test_an_entity_deleted_by_esper_exits_its_pairs(bodies_app) -> None:
    app, bodies, log = bodies_app
    a = place(app, bodies, 1.0, (0, 0, 0))
    b = place(app, bodies, 1.0, (1, 0, 0))
    app.update()
    assert log.frames[-1]["CollisionEnter"] == {(a, b)}
    (event,) = app.read(CollisionEnter)
    assert a in event and b in event and event.other(a) == b and event.other(b) == a
    with app.use_world():
        esper.delete_entity(b)  # deferred: gone when the stage ends
    bodies.remove(b)
    app.update()
    assert log.frames[-1]["CollisionExit"] == {(a, b)}
    app.update()
    assert log.frames[-1] == {"CollisionEnter": set(), "CollisionStay": set(),
                              "CollisionExit": set()}


def test_overlapping_query_and_the_collider_view(bodies_app) -> None:
    app, bodies, _ = bodies_app
    colliders = [Collider(0.6) for _ in range(4)]
    entities = [app.spawn(c) for c in colliders]
    for k, e in enumerate(entities):
        bodies.add(e, position=(k * 1.0, 0, 0))  # each touches its neighbours only
    app.update()
    collisions = app.resource(Collisions)
    assert sorted(collisions.overlapping(entities[1]).tolist()) == [entities[0], entities[2]]
    assert colliders[0].overlapping().tolist() == [entities[1]]
    centre, radius = colliders[3].world_sphere
    assert centre.tolist() == [3, 0, 0] and radius == pytest.approx(0.6)
    colliders[3].radius = 0.1  # smaller: no longer reaches entity 2
    app.update()
    assert colliders[3].overlapping().tolist() == []
    with pytest.raises(ColliderError, match="entity 999 has no Collider"):
        collisions.overlapping(999)


def test_layers_and_masks(bodies_app) -> None:
    app, bodies, log = bodies_app
    rng = np.random.default_rng(9)
    spec = []
    for _ in range(30):
        layer = int(1 << rng.integers(0, 3))
        mask = int(rng.choice([ALL, 1, 2, 4, 3, 6, 0]))
        e = app.spawn(Collider(1.0, layer=layer, mask=mask))
        bodies.add(e, position=rng.uniform(-3, 3, 3))
        spec.append((e, layer, mask))
    app.update()
    entities = [e for e, _, _ in spec]
    rows = [bodies.row(e) for e in entities]
    expected = brute_overlaps(entities, bodies.position[rows], [1.0] * 30,
                              [s[1] for s in spec], [s[2] for s in spec])
    assert log.frames[-1]["CollisionEnter"] == expected
    unmasked = brute_overlaps(entities, bodies.position[rows], [1.0] * 30)
    assert len(unmasked) > len(expected) > 0
    # a mask changed at run time takes effect in the next frame
    with app.use_world():
        for _, collider in esper.get_component(Collider):
            collider.mask = ALL
            collider.layer = 1
    app.update()
    assert {tuple(p) for p in app.resource(Collisions).pairs.tolist()} == unmasked


def test_stay_events_can_be_turned_off() -> None:
    from collision_support import EventLog
    from sinewy.collision.plugin import CollisionPlugin
    from sinewy.core.app import App

    app = App([CollisionPlugin(stay_events=False)], headless=True)
    bodies = app.table("bodies", {"position": ((3,), np.float32)})
    app.build()
    app.resource(Collisions).follow(bodies)
    log = EventLog(app)
    for x in (0, 1):
        bodies.add(app.spawn(Collider(1.0)), position=(x, 0, 0))
    for _ in range(3):
        app.update()
    assert [len(f["CollisionEnter"]) for f in log.frames] == [1, 0, 0]
    assert all(not f["CollisionStay"] for f in log.frames)
