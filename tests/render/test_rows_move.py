"""Meshes and submeshes stay drawn at their own Transforms while other entities' Transforms
come and go (the transform table's rows move under them), frame after frame."""

from __future__ import annotations

import numpy as np
import pytest
from sinewy.core import App
from sinewy.render import Camera3D, Material, Model, Recorder, RenderPlugin, Transform
from sinewy.render.camera import spawn_camera
from sinewy.render.graphics import GameObject

pytestmark = pytest.mark.gl


def scene(churn: bool) -> list[np.ndarray]:
    app = App([RenderPlugin(96, 64, headless=True)], headless=True)
    spawn_camera(app, Camera3D(), position=(0, 0, 12), target=(0, 0, 0))
    spare = [app.spawn(Transform()) for _ in range(6)] if churn else []
    colours = [(1, 0.2, 0.2), (0.2, 1, 0.2), (0.2, 0.4, 1)]
    for index, colour in enumerate(colours):
        GameObject(app, Model.cube(), Material(color=colour), position=(3.0 * index - 3, 0, 0))
    recorder = Recorder()
    app.insert_resource(recorder)
    app.startup()
    for _ in range(6):
        if spare:  # a Transform-only entity goes: the last row moves into its hole
            app.despawn(spare.pop(0))
        app.update()
    app.shutdown()
    return recorder.frames


def test_drawn_objects_keep_their_places_while_other_rows_move() -> None:
    churned, clean = scene(True), scene(False)
    assert len(churned) == len(clean) == 6
    for a, b in zip(churned, clean, strict=True):
        assert np.array_equal(a, b)
    assert len({tuple(map(tuple, f[32][::8])) for f in clean}) == 1 and clean[0].max() > 100
