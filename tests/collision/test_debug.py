"""The debug draw, headless through the render plugin: toggled at run time, touching spheres
in their own colour, the hierarchy's enclosing spheres."""

from __future__ import annotations

import numpy as np
import pytest
from sinewy.collision.colliders import Collider
from sinewy.collision.debug import CollisionDebug
from sinewy.collision.plugin import CollisionPlugin
from sinewy.core.app import App, Order, Stage

pytestmark = pytest.mark.gl


def colour_mask(frame: np.ndarray, rgba: tuple[float, ...]) -> np.ndarray:
    target = np.array(rgba[:3]) * 255
    return (np.abs(frame.astype(int) - target) <= 12).all(axis=2)


def scene():
    from sinewy.render import Camera3D, Renderer, RenderPlugin, Transform, spawn_camera

    app = App([RenderPlugin(320, 192, headless=True), CollisionPlugin()], headless=True)
    spawn_camera(app, Camera3D(clear_color=(0, 0, 0, 1)), position=(0, 0, 10), target=(0, 0, 0))
    left = [app.spawn(Transform((-4 + 1.2 * k, 0, 0)), Collider(1.0)) for k in range(2)]
    right = app.spawn(Transform((4, 0, 0)), Collider(1.0))
    parent = Transform((0, 3, 0))
    child = Transform((1.5, 0, 0))
    parent.add_child(child)
    family = [app.spawn(parent, Collider(0.5)), app.spawn(child, Collider(0.5))]
    frames: list[np.ndarray] = []
    app.build()  # the read runs after render's draw, both at LAST
    app.add_system(lambda app: frames.append(app.resource(Renderer).read()), Stage.RENDER,
                   order=Order.LAST)
    return app, frames, left, right, family


def test_toggled_at_run_time_with_touching_spheres_highlighted() -> None:
    app, frames, *_ = scene()
    debug_off = []
    app.update()
    debug_off.append(frames[-1])
    settings = app.resource(CollisionDebug)
    settings.enabled = True
    app.update()
    on = frames[-1]
    red, green, blue = (colour_mask(on, getattr(settings, k))
                        for k in ("touching", "idle", "bounds"))
    height, width = red.shape
    ys, xs = np.nonzero(red)
    assert len(xs) > 50 and xs.max() < width * 0.45  # the touching pair, on the left
    ys, xs = np.nonzero(green)
    assert len(xs) > 50
    assert (xs > width * 0.6).sum() > 25  # the lone sphere, right, and the family's child
    ys, xs = np.nonzero(blue)  # the sphere enclosing parent and child, up top
    assert len(xs) > 30 and ys.max() < height / 2
    for mask in (red, green, blue):
        assert not colour_mask(debug_off[0], (1.0, 0.15, 0.1))[mask].any()
    settings.enabled = False
    app.update()
    assert not any(colour_mask(frames[-1], getattr(settings, k)).sum() > 5
                   for k in ("touching", "idle", "bounds"))
    settings.enabled = True
    settings.hierarchy = False
    app.update()
    assert colour_mask(frames[-1], settings.touching).sum() > 50
    assert colour_mask(frames[-1], settings.bounds).sum() <= 5
    app.shutdown()


def test_the_rings_follow_a_moving_sphere_and_change_colour() -> None:
    from sinewy.render import Transform

    app, frames, left, right, _ = scene()
    app.resource(CollisionDebug).enabled = True
    settings = app.resource(CollisionDebug)
    with app.use_world():
        import esper

        mover = esper.component_for_entity(right, Transform)
    app.update()
    before = colour_mask(frames[-1], settings.idle)
    for _ in range(3):
        mover.position = (-1.0, 0, 0)  # onto the touching pair's right neighbour
        app.update()
    after = frames[-1]
    _ys, xs = np.nonzero(colour_mask(after, settings.touching))
    assert (xs > after.shape[1] * 0.4).sum() > 10  # red now reaches the middle
    assert colour_mask(after, settings.idle)[:, int(after.shape[1] * 0.6):].sum() \
        < before[:, int(after.shape[1] * 0.6):].sum()
    assert len(left) == 2
    app.shutdown()


def test_mesh_boxes_capsules_and_contacts_are_drawn_when_on() -> None:
    from course import Level
    from sinewy.collision import MeshCollider, TriangleMesh
    from sinewy.render import Camera3D, Renderer, RenderPlugin, Transform, spawn_camera

    app = App([RenderPlugin(320, 192, headless=True), CollisionPlugin()], headless=True)
    spawn_camera(app, Camera3D(clear_color=(0, 0, 0, 1)), position=(0, 2.5, 5), target=(0, 0, 0))
    app.spawn(MeshCollider(TriangleMesh(*Level().floor(3).arrays())))
    app.spawn(Transform((-1.5, 0.3, 0)), Collider(0.5))  # sinks 0.2 into the floor
    frames: list[np.ndarray] = []
    app.build()
    app.add_system(lambda app: frames.append(app.resource(Renderer).read()), Stage.RENDER,
                   order=Order.LAST)
    settings = app.resource(CollisionDebug)
    app.update()
    kinds = ("bvh", "capsule", "contact")
    assert all(colour_mask(frames[-1], getattr(settings, k)).sum() <= 5 for k in kinds)
    settings.enabled = True
    settings.capsules = (np.array([[2.0, 0.4, 0]]), np.array([[2.0, 1.4, 0]]), 0.4)
    settings.contact_size = 0.4
    app.update()
    frame = frames[-1]
    width = frame.shape[1]
    for kind in kinds:
        mask = colour_mask(frame, getattr(settings, kind))
        assert mask.sum() > 20, kind
    xs = np.nonzero(colour_mask(frame, settings.capsule))[1]
    assert xs.min() > width / 2  # the capsule, right of centre
    xs = np.nonzero(colour_mask(frame, settings.contact))[1]
    assert xs.max() < width / 2  # the contact under the ball, left
    settings.enabled = False
    app.update()
    assert all(colour_mask(frames[-1], getattr(settings, k)).sum() <= 5 for k in kinds)
    app.shutdown()
