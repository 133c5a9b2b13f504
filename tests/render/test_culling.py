"""Frustum culling by bounding spheres: objects outside the view are not drawn (fewer draws,
the same picture), objects reaching into it are; checked against a brute-force test of the
sphere's points."""

from __future__ import annotations

import numpy as np
import pytest
from sinewy.core.app import App
from sinewy.core.math import look_at, perspective
from sinewy.render.camera import Camera3D, spawn_camera
from sinewy.render.culling import runs, visible, world_spheres
from sinewy.render.graphics import GameObject
from sinewy.render.pbr import PbrMaterial
from sinewy.render.plugin import RenderPlugin
from sinewy.render.submesh import Submesh
from sinewy.render.system import Renderer
from sinewy.render.transform import Transform
from test_submesh import cube_mesh

pytestmark = pytest.mark.gl


def test_visible_matches_brute_force_over_the_sphere() -> None:
    """A sphere is kept when some point of it is inside the clip volume (sampled densely), and
    culled when it is wholly outside a plane; near a frustum corner a sphere may be kept
    while wholly outside (the plane test is conservative), never the other way round."""
    rng = np.random.default_rng(3)
    matrix = perspective(1.0, 1.3, 0.5, 30.0) @ look_at(np.array([0.0, 2.0, 8.0]),
                                                        np.zeros(3))
    centres = rng.uniform(-25, 25, (400, 3))
    radii = rng.uniform(0.1, 3.0, 400)
    kept = visible(matrix, centres, radii)
    directions = rng.normal(size=(2000, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    offsets = directions * rng.uniform(0, 1, (2000, 1)) ** (1 / 3)
    for centre, radius, keep in zip(centres, radii, kept, strict=True):
        points = np.c_[centre + offsets * radius, np.ones(len(offsets))] @ matrix.T
        inside = (np.abs(points[:, :3]) <= points[:, 3:]).all(axis=1).any()
        assert keep or not inside, (centre, radius)
    assert 20 < kept.sum() < 380  # both kinds occur


def test_world_spheres_follow_position_and_scale() -> None:
    worlds = np.tile(np.eye(4, dtype=np.float32), (2, 1, 1))
    worlds[1, :3, :3] *= np.diag([1.0, 3.0, 2.0]).astype(np.float32)
    worlds[1, :3, 3] = (5, 0, 0)
    centres, radii = world_spheres(worlds, np.array([0.0, 1.0, 0.0]), 2.0)
    np.testing.assert_allclose(centres, [[0, 1, 0], [5, 3, 0]])
    np.testing.assert_allclose(radii, [2.0, 6.0])


def test_runs() -> None:
    np.testing.assert_array_equal(runs(np.array([1, 1, 0, 1, 0, 0, 1], bool)),
                                  [[0, 2], [3, 1], [6, 1]])
    assert runs(np.zeros(3, bool)).shape == (0, 2)


def scene(positions, *, submeshes: bool) -> tuple[np.ndarray, int]:
    """A frame of unit cubes at ``positions`` (one instanced group) and its draw calls."""
    app = App([RenderPlugin(96, 72, headless=True)], headless=True)
    spawn_camera(app, Camera3D(clear_color=(0, 0, 0, 1)), position=(0.0, 0.0, 8.0),
                 target=(0, 0, 0))
    material = PbrMaterial((0.8, 0.4, 0.2))
    mesh, model = cube_mesh()
    for position in positions:
        if submeshes:
            for part in range(2):
                app.spawn(Transform(position), Submesh(mesh, part, material))
        else:
            GameObject(app, model, material, position=position)
    app.update()
    renderer = app.resource(Renderer)
    shot, calls = renderer.read().astype(int), renderer.draw_calls
    app.shutdown()
    return shot, calls


@pytest.mark.parametrize("submeshes", [False, True])
def test_objects_outside_the_view_are_not_drawn(submeshes: bool, gl) -> None:
    seen = [(-1.5, 0.0, 0.0), (1.5, 0.0, 0.0)]
    hidden = [(0.0, 0.0, 12.0), (40.0, 0.0, 0.0), (0.0, -30.0, 0.0)]  # behind, right, below
    edge = [(6.2, 0.0, 0.0)]  # its centre just past the frame's right edge: partly seen
    everything = [seen[0], *hidden[:2], seen[1], hidden[2], *edge]
    shot, calls = scene(everything, submeshes=submeshes)
    alone, alone_calls = scene([*seen, *edge], submeshes=submeshes)
    assert np.abs(shot - alone).max() == 0
    assert shot[:, -3:].max() > 0  # the edge cube shows
    parts = 2 if submeshes else 1
    # runs of visible members: [seen0], [seen1], [edge] (the hidden ones split them)
    assert calls == (1 if submeshes else 3) * parts, calls
    assert alone_calls == parts
