"""RenderPlugin: the window or headless context, the render system, and ``sinewy run --record``."""

from __future__ import annotations

import argparse
import re
from dataclasses import dataclass

from sinewy.core.app import App, Order, Stage, Window
from sinewy.core.columns import Table
from sinewy.core.plugin import Plugin, hookimpl
from sinewy.render.capture import Recorder
from sinewy.render.context import RenderContext, display_available
from sinewy.render.graphics import DirectionalLight
from sinewy.render.lights import Output, Sky
from sinewy.render.shadows import ShadowSettings
from sinewy.render.sprites import Sprites
from sinewy.render.system import Renderer
from sinewy.render.transform import TRANSFORM_COLUMNS, Transforms


@dataclass
class RenderSettings:
    """Resource: the frame size, the window title, whether to render headless (None: when the
    App is headless or no display is there), whether a window waits for vertical sync and its
    ``msaa`` samples per pixel (0, 2, 4 or 8: multisample anti-aliasing, windows and headless;
    0 by default, as the golden images are drawn; 4 smooths every edge); how
    the PBR path shows linear light: ``exposure`` (a multiplier), ``tone_mapping``
    (``"neutral"``: Khronos PBR Neutral, ``"aces"`` or ``"none"``), and exponential fog of
    ``fog_density`` per world unit (0: none) towards linear ``fog_color``."""

    width: int = 640
    height: int = 480
    title: str = "sinewy"
    headless: bool | None = None
    vsync: bool = True
    msaa: int = 0
    exposure: float = Output.exposure  # defaults kept once, by Output and ShadowSettings
    tone_mapping: str = Output.tone_mapping
    fog_color: tuple[float, float, float] = Output.fog_color
    fog_density: float = Output.fog_density
    shadows: bool = ShadowSettings.shadows
    shadow_size: int = ShadowSettings.shadow_size
    shadow_cascades: int = ShadowSettings.shadow_cascades
    shadow_distance: float = ShadowSettings.shadow_distance
    shadow_bias: float = ShadowSettings.shadow_bias
    shadow_taps: int = ShadowSettings.shadow_taps

    def output(self) -> Output:
        """The output settings, checked."""
        return Output(self.exposure, self.tone_mapping, self.fog_color, self.fog_density)

    def shadow_settings(self) -> ShadowSettings:
        """The shadow settings, checked (``shadows`` says what each field means)."""
        return ShadowSettings(self.shadows, self.shadow_size, self.shadow_cascades,
                              self.shadow_distance, self.shadow_bias, self.shadow_taps)


MAX_SIZE = 16384  # the frame size every OpenGL 4.3 driver supports (GL_MAX_RENDERBUFFER_SIZE)


def _size(text: str) -> tuple[int, int]:
    match = re.fullmatch(r"(\d+)x(\d+)", text)
    if not match or not all(1 <= int(n) <= MAX_SIZE for n in match.groups()):
        raise argparse.ArgumentTypeError(
            f"--size {text!r}: expected WIDTHxHEIGHT of at most {MAX_SIZE} each, like 640x480"
        )
    return int(match.group(1)), int(match.group(2))


def sync_system(app: App) -> None:
    """INPUT: bind the Transforms and Sprites spawned since the last frame to their tables, so
    that the UPDATE steps see them in the columns."""
    app.resource(Transforms).sync()
    app.resource(Sprites).sync()


def end_step_system(app: App) -> None:
    """UPDATE: keep the last two steps' transforms and sprites for render interpolation."""
    app.resource(Transforms).end_step()
    app.resource(Sprites).end_step()


def render_system(app: App) -> None:
    """RENDER: draw the frame (interpolated by ``app.time.alpha``), record it, present it."""
    renderer = app.resource(Renderer)
    renderer.light = app.resource(DirectionalLight)  # the resource may have been replaced
    renderer.sky = app.resource(Sky)
    settings = app.resource(RenderSettings)
    renderer.output, renderer.shadow_settings = settings.output(), settings.shadow_settings()
    with renderer.context.use():
        renderer.render(app.time.alpha)
        if app.has_resource(Recorder):
            app.resource(Recorder).offer(renderer.read)
        still_open = renderer.context.end_frame()
    window = app.resource(Window)
    window.width, window.height = renderer.context.size
    if not still_open:
        app.exit()


class RenderPlugin(Plugin):
    """Draws the world: Transforms, GraphicsObjects, Sprites and Cameras, in a glfw window or
    headless (EGL, offscreen). Resources: ``RenderSettings``, ``Transforms``, ``Sprites``,
    ``DirectionalLight``, ``Sky``; from startup ``Renderer`` and ``Window``."""

    name = "render"
    distribution = "sinewy-render"

    def __init__(
        self,
        width: int = 640,
        height: int = 480,
        *,
        headless: bool | None = None,
        title: str = "sinewy",
        vsync: bool = True,
        msaa: int = 0,
    ) -> None:
        self.settings = RenderSettings(width, height, title, headless, vsync, msaa)

    @hookimpl
    def sinewy_run_options(self, parser: argparse.ArgumentParser) -> None:
        parser.add_argument(
            "--record", metavar="FILE", default=None,
            help="record the frames to FILE.gif (animated) or FILE.png (the last frame)",
        )
        parser.add_argument(
            "--size", metavar="WxH", type=_size, default=None, help="frame size, default 640x480"
        )

    @hookimpl
    def sinewy_configure(self, app: App, options: argparse.Namespace) -> None:
        settings = app.resource(RenderSettings) if app.has_resource(RenderSettings) else None
        size = getattr(options, "size", None)
        if size is not None:
            for target in {id(s): s for s in (self.settings, settings) if s}.values():
                target.width, target.height = size
        record = getattr(options, "record", None)
        if record:
            app.insert_resource(Recorder(record, fps=1 / app.time.fixed_dt))

    @hookimpl
    def sinewy_build(self, app: App) -> None:
        if not app.has_resource(RenderSettings):
            app.insert_resource(self.settings)
        if not app.has_resource(DirectionalLight):
            app.insert_resource(DirectionalLight())
        if not app.has_resource(Sky):
            app.insert_resource(Sky())
        table = Table(app.arena, TRANSFORM_COLUMNS, name="transform")
        app.insert_resource(Transforms(table, world=app.world))
        app.insert_resource(Sprites(app.arena, world=app.world))
        app.add_system(sync_system, Stage.INPUT)
        # after every game system of their stage: a step's end, a frame's last word
        app.add_system(end_step_system, Stage.UPDATE, order=Order.LAST)
        app.add_system(render_system, Stage.RENDER, order=Order.LAST)

    @hookimpl
    def sinewy_startup(self, app: App) -> None:
        settings = app.resource(RenderSettings)
        headless = settings.headless
        if headless is None:
            headless = app.headless or not display_available()
        context = RenderContext.create(
            settings.width, settings.height, headless=headless, title=settings.title,
            vsync=settings.vsync, samples=settings.msaa,
        )
        renderer = Renderer(
            context, app.resource(Transforms), app.resource(Sprites), app.resource(DirectionalLight)
        )
        app.insert_resource(renderer)
        app.insert_resource(Window(context.window, *context.size))

    @hookimpl
    def sinewy_shutdown(self, app: App) -> None:
        try:
            if app.has_resource(Recorder):
                app.resource(Recorder).save()
        finally:
            if app.has_resource(Renderer):
                app.resource(Renderer).release()
                window = app.resource(Window)
                window.handle = None
