"""Scenes with text for the golden-image and App tests (each a game ``setup(app)``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from fontmaker import PIXELS, make_font
from sinewy.core.app import App
from sinewy.core.math import quat_from_axis_angle
from sinewy.fonts import Font, FontsPlugin, Text
from sinewy.render import (
    Camera2D,
    Camera3D,
    GameObject,
    Material,
    Model,
    Recorder,
    RenderPlugin,
    Sprite,
    SpriteSheet,
    Texture,
    spawn_camera,
)

SIZE = (320, 240)
KERN_FEATURES = "feature kern { pos A V -100; pos T o -200; } kern;"


def text_app(size: tuple[int, int] = SIZE) -> App:
    """A headless App with render and fonts."""
    return App(plugins=[RenderPlugin(*size, headless=True), FontsPlugin()], headless=True)


def render(setup, frames: int = 2, size: tuple[int, int] = SIZE) -> np.ndarray:
    """The last of ``frames`` frames of the scene ``setup``."""
    app = text_app(size)
    setup(app)
    recorder = Recorder()
    app.insert_resource(recorder)
    app.run(frames=frames)
    return recorder.frames[-1]


def test_ttf(folder: Path) -> Font:
    """The fontmaker font with GPOS kerning, at 2 pixels per square."""
    return Font.from_truetype(make_font(folder / "scene.ttf", features=KERN_FEATURES),
                              2 * PIXELS)


def hud_over_3d(app: App, score: str = "SCORE 01234") -> None:
    """A lit cube over a ground plane, then a HUD camera with texts in the default font:
    a score (scale 2, top-left), a wrapped centred message in colour, a right-aligned line,
    and a translucent bar sprite under a label."""
    spawn_camera(app, Camera3D(clear_color=(0.08, 0.1, 0.16, 1.0)),
                 position=(3.0, 2.5, 5.0), target=(0.0, 0.3, 0.0))
    GameObject(app, Model.plane(8.0), Material(color=(0.5, 0.5, 0.45)), position=(0, -0.75, 0))
    GameObject(app, Model.cube(), Material(color=(0.9, 0.3, 0.2)),
               rotation=quat_from_axis_angle(np.array([0, 1, 0], np.float32), np.float32(0.5)))
    app.spawn(Camera2D(clear_color=None, order=1))
    app.spawn(Sprite(SpriteSheet(Texture.solid()), position=(260, 20), scale=(100, 16),
                     color=(0, 0, 0, 0.6)))
    app.spawn(Text(score, position=(6, 234), anchor="top", scale=2))
    app.spawn(Text("Get ready, player one! The quick brown fox jumps.", position=(160, 120),
                   align="center", anchor="middle", width=200, color=(1, 0.85, 0.2),
                   line_spacing=1.2))
    app.spawn(Text("LIVES 3", position=(312, 20), align="right", anchor="middle",
                   color=(0.4, 1, 0.5)))



def kerned_ttf(app: App, font: Font) -> None:
    """Texts of a TrueType font: kerned pairs, the three alignments, scale 2, two colours."""
    app.spawn(Camera2D(clear_color=(0.1, 0.1, 0.1, 1.0)))
    app.spawn(Text("AVAT Too", font, position=(10, 220), anchor="top"))
    app.spawn(Text("AV AV\nHTo", font, position=(160, 160), align="center", anchor="middle",
                   color=(0.3, 0.8, 1.0)))
    app.spawn(Text("gHoT?", font, position=(310, 60), align="right", scale=2,
                   color=(1.0, 0.5, 0.3)))


def bitmap_font(app: App, font: Font) -> None:
    """A BMFont's glyphs from two pages, on a 2D camera of its own viewport (clear colour)."""
    app.spawn(Camera2D(clear_color=(0.2, 0.15, 0.25, 1.0)))
    app.spawn(Text("AB? BA\nBAB", font, position=(20, 200), anchor="top", scale=3))
