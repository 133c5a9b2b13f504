"""Known scenes for the golden-image, window and CLI tests (each is a game ``setup(app)``)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from sinewy.core.app import App, Stage
from sinewy.core.math import quat_from_axis_angle
from sinewy.render.camera import Camera2D, Camera3D, spawn_camera
from sinewy.render.capture import Recorder
from sinewy.render.graphics import GameObject
from sinewy.render.material import Material, Texture
from sinewy.render.model import Model
from sinewy.render.plugin import RenderPlugin
from sinewy.render.sprites import Sprite, SpriteSheet

SIZE = (320, 240)
# Image tolerance (golden images, window vs headless): mean absolute difference per channel
# (0..255) at most MEAN_TOLERANCE, and at most PIXEL_FRACTION_TOLERANCE of the pixels with a
# channel off by more than PIXEL_THRESHOLD. llvmpipe renders a headless frame bit-identically run
# to run; a GLX window under Xvfb differs from it in about 5 edge pixels of 76800 (mean 0.011).
# One missing 20-pixel HUD sprite is about 320 pixels: far past the 15 allowed.
MEAN_TOLERANCE = 0.05
PIXEL_THRESHOLD = 16
PIXEL_FRACTION_TOLERANCE = 0.0002
Y_AXIS = np.array([0.0, 1.0, 0.0], np.float32)


def sheet_pixels(cell: int = 8) -> np.ndarray:
    """A 4x2 sprite sheet: each cell a distinct colour disc on a transparent background."""
    colors = [(255, 64, 64), (64, 255, 64), (64, 64, 255), (255, 255, 64),
              (255, 64, 255), (64, 255, 255), (255, 160, 32), (255, 255, 255)]
    pixels = np.zeros((2 * cell, 4 * cell, 4), np.uint8)
    yy, xx = np.mgrid[0:cell, 0:cell] + 0.5
    disc = (yy - cell / 2) ** 2 + (xx - cell / 2) ** 2 <= (cell / 2) ** 2
    for index, color in enumerate(colors):
        row, col = divmod(index, 4)
        block = pixels[row * cell:(row + 1) * cell, col * cell:(col + 1) * cell]
        block[disc] = (*color, 255)
    return pixels


def scene_3d_hud(app: App) -> GameObject:
    """A lit cube with two child spheres above a ground plane (perspective), and a HUD of
    sprites (an orthographic camera, one unit per pixel) drawn on top."""
    spawn_camera(app, Camera3D(clear_color=(0.08, 0.1, 0.16, 1.0)),
                 position=(3.0, 2.5, 5.0), target=(0.0, 0.3, 0.0))
    GameObject(app, Model.plane(8.0), Material(color=(0.5, 0.5, 0.45)), position=(0, -0.75, 0))
    cube = GameObject(app, Model.cube(), Material(color=(0.9, 0.3, 0.2)),
                      rotation=quat_from_axis_angle(Y_AXIS, np.float32(0.5)))
    for x, color in ((1.4, (0.2, 0.8, 0.3)), (-1.4, (0.3, 0.4, 0.95))):
        GameObject(app, Model.sphere(), Material(color=color), position=(x, 0.2, 0),
                   scale=0.8, parent=cube)
    app.spawn(Camera2D(clear_color=None, order=1))
    sheet = SpriteSheet(Texture(sheet_pixels(), filter="nearest"), 4, 2)
    for i in range(8):
        app.spawn(Sprite(sheet, position=(20 + 24 * i, 220), scale=20, frame=i))
    bar = SpriteSheet(Texture.solid())
    app.spawn(Sprite(bar, position=(260, 20), scale=(100, 12), color=(1, 1, 1, 0.5)))
    return cube


def scene_sprites(app: App) -> None:
    """Many sprites of two sheets under a centred orthographic camera (10 units tall): rotation,
    scale, tint, frames, and alpha blending where they overlap."""
    app.spawn(Camera2D(height=10.0, clear_color=(0.15, 0.15, 0.15, 1.0)))
    sheet = SpriteSheet(Texture(sheet_pixels(16), filter="nearest"), 4, 2)
    solid = SpriteSheet(Texture.solid())
    for i in range(24):
        angle = i / 24 * 2 * np.pi
        app.spawn(Sprite(sheet, position=(3.5 * np.cos(angle), 3.5 * np.sin(angle)),
                         rotation=angle, scale=0.6 + 0.04 * i, frame=i))
    app.spawn(Sprite(solid, position=(-1, 0), scale=(3, 3), color=(1, 0, 0, 1)))
    app.spawn(Sprite(solid, position=(1, 0), scale=(3, 3), color=(0, 0, 1, 0.5)))


def scene_split_screen(app: App) -> None:
    """Two perspective cameras side by side (viewports), each with its own clear colour."""
    spawn_camera(app, Camera3D(viewport=(0, 0, 0.5, 1), clear_color=(0.3, 0.1, 0.1, 1)),
                 position=(0, 0, 4), target=(0, 0, 0))
    spawn_camera(app, Camera3D(viewport=(0.5, 0, 0.5, 1), clear_color=(0.1, 0.1, 0.3, 1)),
                 position=(4, 3, 0.01), target=(0, 0, 0))
    GameObject(app, Model.cube(1.5), Material(color=(0.9, 0.9, 0.2)))


def spinning(app: App) -> None:
    """scene_3d_hud with the cube turning a little every fixed step (for recordings)."""
    cube = scene_3d_hud(app)

    def spin(app: App) -> None:
        angle = np.float32(0.5 + 0.2 * app.time.step)
        cube.transform.rotation = quat_from_axis_angle(Y_AXIS, angle)

    app.add_system(spin, Stage.UPDATE)


def render_scene(setup, frames: int = 2, *, headless: bool = True,
                 size: tuple[int, int] = SIZE) -> np.ndarray:
    """The last of ``frames`` frames of the scene ``setup`` (headless or in a window)."""
    app = App(plugins=[RenderPlugin(*size, headless=headless)], headless=headless)
    setup(app)
    recorder = Recorder()
    app.insert_resource(recorder)
    app.run(frames=frames)
    assert len(recorder.frames) == frames
    return recorder.frames[-1]


def image_difference(actual: np.ndarray, expected: np.ndarray) -> tuple[float, float]:
    """(mean absolute difference, fraction of pixels off by more than PIXEL_THRESHOLD)."""
    diff = np.abs(actual.astype(np.int16) - expected.astype(np.int16))
    return float(diff.mean()), float((diff.max(axis=2) > PIXEL_THRESHOLD).mean())


def assert_similar(actual: np.ndarray, expected: np.ndarray, what: str) -> None:
    """Fail unless the two frames match within the tolerance stated above."""
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape}, not {expected.shape}"
    mean, fraction = image_difference(actual, expected)
    assert mean <= MEAN_TOLERANCE and fraction <= PIXEL_FRACTION_TOLERANCE, (
        f"{what}: mean abs diff {mean:.3f} (tolerance {MEAN_TOLERANCE}), {fraction:.4%} of "
        f"pixels off by > {PIXEL_THRESHOLD} (tolerance {PIXEL_FRACTION_TOLERANCE:.2%})"
    )


GOLDEN = Path(__file__).parent / "golden"
REGENERATE = os.environ.get("SINEWY_REGEN_GOLDEN") == "1"


def assert_golden(frame: np.ndarray, name: str) -> None:
    """Compare ``frame`` with tests/render/golden/<name>.png within the stated tolerance;
    SINEWY_REGEN_GOLDEN=1 rewrites the PNG instead."""
    from sinewy.render.capture import load_png, save_png

    path = GOLDEN / f"{name}.png"
    if REGENERATE:
        save_png(frame, path)
        return
    assert path.exists(), f"{path} is missing: run with SINEWY_REGEN_GOLDEN=1 to create it"
    assert_similar(frame, load_png(path), name)
