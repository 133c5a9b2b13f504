"""sinewy-plugin-hello: a third-party plugin that draws an overlay on every game it runs with,
with no change to the game: frames per second (wall clock) and the number of entities, in the
bottom-right corner of the frame, in the pixel font of sinewy-fonts.

Install it (``pip install examples/plugin-hello``) and ``sinewy plugins`` lists ``hello``;
``sinewy run`` adds it to every game, as it adds every installed plugin.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from sinewy.core import App, Plugin, Stage, Window, hookimpl
from sinewy.fonts import Text
from sinewy.render import Camera2D, Transform

MARGIN = 4  # pixels from the frame's edges
EVERY = 0.5  # seconds between two updates of the numbers


@dataclass
class Overlay:
    """Resource: the overlay's text and the frames counted since its last update."""

    text: Text = field(default_factory=lambda: Text("", align="right", anchor="bottom",
                                                    color=(1.0, 1.0, 0.6, 0.85)))
    frames: int = 0
    since: float = field(default_factory=time.perf_counter)
    fps: float = 0.0


def corner(app: App) -> tuple[tuple[float, float], float]:
    """The bottom-right corner (less the margin) of what the frontmost 2D camera shows, in its
    world units, and its world units per pixel (cameras turned about their axis aside)."""
    cameras = sorted(app.query(Camera2D), key=lambda found: found[1].order)
    if not cameras:  # a 3D game: a 2D camera over it that draws the overlay (and its sprites)
        app.spawn(Camera2D(clear_color=None, order=1 << 30))
        cameras = app.query(Camera2D)
    entity, camera = cameras[-1]
    window = app.resource(Window)
    _, _, width, height = camera.pixel_viewport((window.width, window.height))
    transform = app.get(entity, Transform, None)
    x, y = (0.0, 0.0) if transform is None else transform.position[:2]
    if camera.height is None:  # a pixel a unit, the camera's position at the bottom-left
        per_pixel, right, bottom = 1.0, x + width, y
    else:  # centred on the camera
        per_pixel = camera.height / height
        right, bottom = x + width * per_pixel / 2, y - camera.height / 2
    return (right - MARGIN * per_pixel, bottom + MARGIN * per_pixel), per_pixel


def draw_overlay(app: App) -> None:
    """RENDER: count the frame; twice a second, write the numbers; place the text."""
    overlay = app.resource(Overlay)
    overlay.frames += 1
    now = time.perf_counter()
    if now - overlay.since >= EVERY:
        overlay.fps = overlay.frames / (now - overlay.since)
        overlay.frames, overlay.since = 0, now
    count = len(app.entities())
    text = overlay.text
    message = f"{overlay.fps:.0f} FPS  {count} ENTITIES"
    position, scale = corner(app)
    if (message, position, scale) != (text.text, text.position, text.scale):  # else no layout
        text.text, text.position, text.scale = message, position, scale


class HelloPlugin(Plugin):
    """The overlay: a ``Text`` entity spawned at startup, updated by a RENDER system."""

    name = "hello"  # the entry point's name
    distribution = "sinewy-plugin-hello"  # its version is this distribution's
    requires = ("fonts",)  # fonts requires render

    @hookimpl
    def sinewy_build(self, app: App) -> None:
        app.insert_resource(Overlay())
        app.add_system(draw_overlay, Stage.RENDER)  # before fonts lays out texts (LATE)

    @hookimpl
    def sinewy_startup(self, app: App) -> None:
        app.spawn(app.resource(Overlay).text)
