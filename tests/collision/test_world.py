"""Mesh colliders in an App: sphere colliders touching a static mesh send enter / stay / exit
through the existing events, with depth and normal; triggers report without blocking ray
casts; ray casts over spheres and meshes return the nearest, checked by hand geometry."""

from __future__ import annotations

import numpy as np
import pytest
from collision_support import bodies_app, place
from course import Level
from sinewy.collision import MeshCollider, MeshColliders, TriangleMesh


def test_a_sphere_falling_onto_a_floor_enters_stays_and_exits():
    app, bodies, log = bodies_app()
    floor = app.spawn(MeshCollider(TriangleMesh(*Level().floor(5).arrays())))
    ball = place(app, bodies, 0.5, (0, 2, 0))
    heights = [2.0, 1.0, 0.45, 0.4, 0.45, 2.0]
    for y in heights:
        bodies.position[bodies.row(ball)] = (0, y, 0)
        app.update()
    pair = (min(ball, floor), max(ball, floor))  # events name the smaller entity first
    kinds = [{k for k, pairs in frame.items() if pair in pairs} for frame in log.frames]
    assert kinds == [set(), set(), {"CollisionEnter"}, {"CollisionStay"}, {"CollisionStay"},
                     {"CollisionExit"}]
    bodies.position[bodies.row(ball)] = (0, 0.3, 0)
    app.update()
    meshes = app.resource(MeshColliders)
    assert meshes.pairs.tolist() == [[ball, floor]]
    assert meshes.depth[0] == pytest.approx(0.2, abs=1e-6)  # radius 0.5, 0.3 above the top
    assert meshes.normal[0] == pytest.approx((0, 1, 0))


def test_layers_masks_and_triggers():
    app, bodies, _ = bodies_app()
    level = TriangleMesh(*Level().floor(5).arrays())
    solid = app.spawn(MeshCollider(level, layer=2))
    zone = app.spawn(MeshCollider(TriangleMesh(*Level().box((0, 3, 0), (1, 1, 1)).arrays()),
                                  trigger=True))
    ignored = place(app, bodies, 0.5, (0, 0.2, 0), mask=1)  # does not collide with layer 2
    inside = place(app, bodies, 0.5, (0.2, 2.2, 0))
    app.update()
    pairs = app.resource(MeshColliders).pairs.tolist()
    assert [ignored, solid] not in pairs and [inside, zone] in pairs
    hits = app.resource(MeshColliders).raycast_many([[3, 10, 3]], [[0, -1, 0]])
    assert hits.entity[0] == solid and hits.distance[0] == pytest.approx(10)  # through the zone
    hits = app.resource(MeshColliders).raycast_many([[0.5, 10, 0.5]], [[0, -1, 0]],
                                                    triggers=True)
    assert hits.entity[0] == zone and hits.distance[0] == pytest.approx(6)
    assert hits.normal[0] == pytest.approx((0, 1, 0)) and hits.triangle[0] >= 0


def test_ray_casts_over_spheres_and_meshes_take_the_nearest():
    app, bodies, _ = bodies_app()
    floor = app.spawn(MeshCollider(TriangleMesh(*Level().floor(5).arrays())))
    ball = place(app, bodies, 1.0, (2, 3, 0))
    app.update()
    hits = app.resource(MeshColliders).raycast_many([[2, 10, 0], [-2, 10, 0]],
                                                    [[0, -1, 0], [0, -1, 0]])
    assert hits.entity.tolist() == [ball, floor]
    assert hits.distance.tolist() == pytest.approx([6.0, 10.0])
    assert hits.normal[0] == pytest.approx((0, 1, 0)) and hits.triangle[0] == -1
    assert np.allclose(hits.point, [[2, 4, 0], [-2, 0, 0]])


def test_capsule_and_box_colliders_touch_meshes_through_the_events():
    from sinewy.collision import BoxCollider, CapsuleCollider

    app, _, log = bodies_app()
    floor = app.spawn(MeshCollider(TriangleMesh(*Level().floor(5).arrays())))
    capsule = CapsuleCollider((0, 2, 0), (0, 3, 0), 0.5)
    box = BoxCollider((2, 2, 0), (0.5, 0.5, 0.5))
    walker, crate = app.spawn(capsule), app.spawn(box)
    app.update()
    assert app.resource(MeshColliders).pairs.tolist() == []
    capsule.start, capsule.end = np.array([0, 0.4, 0]), np.array([0, 1.4, 0])  # 0.1 deep
    turn = np.radians(45)  # a corner down: 0.5 * sqrt(2) below its centre
    box.rotation = np.array([[np.cos(turn), -np.sin(turn), 0], [np.sin(turn), np.cos(turn), 0],
                             [0, 0, 1]])
    box.centre = np.array([2, 0.6, 0])
    app.update()
    meshes = app.resource(MeshColliders)
    by_shape = {int(a): row for row, (a, b) in enumerate(meshes.pairs) if b == floor}
    assert set(by_shape) == {walker, crate}
    assert meshes.depth[by_shape[walker]] == pytest.approx(0.1, abs=1e-9)
    assert meshes.depth[by_shape[crate]] == pytest.approx(0.5 * np.sqrt(2) - 0.6, abs=1e-9)
    assert meshes.normal[by_shape[walker]] == pytest.approx((0, 1, 0))
    assert meshes.normal[by_shape[crate]] == pytest.approx((0, 1, 0))
    entered = log.frames[-1]["CollisionEnter"]
    assert {(min(floor, e), max(floor, e)) for e in (walker, crate)} <= entered
