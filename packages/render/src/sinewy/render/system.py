"""The render system (Stage.RENDER): world matrices, sprite packing, then every camera in order.

Each 3D camera first renders the shadow maps for its view (``shadows.py``), then draws the
graphics objects and submeshes inside its view with depth testing (the lit path with the
directional light, PBR materials with the Lighting block), then the blended ones back to front;
2D cameras draw the sprites with alpha blending and no depth test. A frame with no camera is
black and warns (a ``RuntimeWarning``, once per renderer).
"""

from __future__ import annotations

import warnings

import esper
import moderngl
import numpy as np
from sinewy.render.camera import Camera, Camera2D, Camera3D, camera_view
from sinewy.render.context import RenderContext
from sinewy.render.graphics import DirectionalLight, MeshRenderer
from sinewy.render.lights import Lighting, Output, Sky
from sinewy.render.shadows import Shadows, ShadowSettings
from sinewy.render.sprites import Sprites
from sinewy.render.submesh import SubmeshRenderer
from sinewy.render.transform import Transform, Transforms

_IDENTITY = np.eye(4, dtype=np.float32)
NO_CAMERA = (
    "render: a frame was drawn with no camera, so it is black; spawn a Camera3D or Camera2D "
    "(spawn_camera(app, Camera3D(), position=..., target=...)); said once per renderer"
)


class Renderer:
    """Resource: the GL context and what is drawn into it each frame."""

    def __init__(
        self,
        context: RenderContext,
        transforms: Transforms,
        sprites: Sprites,
        light: DirectionalLight | None = None,
    ) -> None:
        self.context = context
        self.transforms = transforms
        self.sprites = sprites
        self.meshes = MeshRenderer(transforms)
        self.submeshes = SubmeshRenderer(transforms)
        #: More 3D passes (``prepare(ctx)``, ``draw(ctx, view_projection, light) -> calls``,
        #: ``release(ctx)``): prepared before the meshes (so a compute pass can fill the vertex
        #: buffers they draw from) and drawn by every 3D camera after them, in order.
        self.drawers: list = []
        self.light = light or DirectionalLight()
        #: The PBR path's ambient light and output (tone mapping, exposure, fog); the plugin
        #: sets them from the ``Sky`` resource and ``RenderSettings`` each frame.
        self.sky = Sky()
        self.output = Output()
        self.shadow_settings = ShadowSettings()
        self.lighting = Lighting()
        self.shadows = Shadows()
        self.draw_calls = 0
        self._warned_no_camera = False

    def cameras(self) -> list[tuple[int, Camera]]:
        """(entity, camera) of every camera in drawing order: ``order``, 3D before 2D, entity."""
        found = [(c.order, 0, e, c) for e, c in esper.get_component(Camera3D)]
        found += [(c.order, 1, e, c) for e, c in esper.get_component(Camera2D)]
        found.sort(key=lambda item: item[:3])
        return [(entity, camera) for _, _, entity, camera in found]

    def render(self, alpha: float = 1.0) -> None:
        """Draw one frame into the context's framebuffer (no present); inside
        ``context.use()``."""
        self.transforms.update(alpha)
        self.draw(alpha)

    def draw(self, alpha: float = 1.0) -> None:
        """``render`` with the world matrices as they are (already computed)."""
        context, ctx = self.context, self.context.ctx
        size = context.begin_frame()
        target = context.framebuffer
        self.sprites.prepare(ctx, alpha, self.transforms)
        for drawer in (*self.drawers, self.meshes, self.submeshes):
            drawer.prepare(ctx)
        drawers = (self.meshes, self.submeshes, *self.drawers)
        calls = 0
        cameras = self.cameras()
        self.lighting.gather(self.light, self.sky, self.output)
        if not cameras:
            target.clear(0.0, 0.0, 0.0, 1.0)
            if not self._warned_no_camera:
                self._warned_no_camera = True
                warnings.warn(NO_CAMERA, RuntimeWarning, stacklevel=2)
        for entity, camera in cameras:
            viewport = camera.pixel_viewport(size)
            transform = esper.try_component(entity, Transform)
            view = _IDENTITY if transform is None else camera_view(transform.world)
            view_projection = camera.view_projection(view, viewport)
            if isinstance(camera, Camera3D):
                calls += self._shadow_pass(ctx, camera, view_projection, drawers)
                target.use()
            target.viewport = viewport
            target.scissor = viewport
            _clear(target, camera, viewport)
            if isinstance(camera, Camera3D):
                ctx.enable(moderngl.DEPTH_TEST)
                ctx.disable(moderngl.BLEND)
                calls += sum(d.draw(ctx, view_projection, self.light) for d in drawers)
                calls += self._draw_blended(ctx, target, view_projection, drawers)
            else:
                ctx.disable(moderngl.DEPTH_TEST)
                ctx.enable(moderngl.BLEND)
                ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
                calls += self.sprites.draw(ctx, view_projection, context.flush)
        target.scissor = None
        target.viewport = (0, 0, *size)
        self.draw_calls = calls

    def _shadow_pass(self, ctx: moderngl.Context, camera: Camera3D,
                     view_projection: np.ndarray, drawers: tuple) -> int:
        """Render the shadow maps for this camera and write the Lighting block; returns the
        draw calls."""
        settings = self.shadow_settings
        casters = self.lighting.casters if settings.shadows else []
        layers = self.shadows.layers(casters, settings, view_projection, camera.near,
                                     camera.far)
        calls = self.shadows.render(ctx, layers, self.lighting.block, settings, drawers)
        self.lighting.bind(ctx)
        return calls

    def _draw_blended(self, ctx: moderngl.Context, target: moderngl.Framebuffer,
                      view_projection: np.ndarray, drawers: tuple) -> int:
        """Draw every blended object after the opaque ones, back to front, depth tested but
        not written; returns the draw calls."""
        draws = [item for d in drawers if hasattr(d, "blended_draws")
                 for item in d.blended_draws(ctx, view_projection, self.light)]
        if not draws:
            return 0
        draws.sort(key=lambda item: -item[0])
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        target.depth_mask = False
        for _, draw in draws:
            draw()
        target.depth_mask = True
        ctx.disable(moderngl.BLEND | moderngl.CULL_FACE)
        return len(draws)

    def read(self) -> np.ndarray:
        """The frame drawn last, (height, width, 3) uint8, top row first. In a window, read it
        before the frame is presented (the ``Recorder`` does); headless it stays readable."""
        return self.context.read()

    def release(self) -> None:
        """Free every GL object, then the context (and window)."""
        ctx = self.context.ctx
        with self.context.use():
            for drawer in (self.meshes, self.submeshes, *self.drawers):
                drawer.release(ctx)
            self.sprites.release(ctx)
            self.lighting.release(ctx)
            self.shadows.release(ctx)
        self.context.release()


def _clear(
    target: moderngl.Framebuffer, camera: Camera, viewport: tuple[int, int, int, int]
) -> None:
    if camera.clear_color is None and not camera.clear_depth:
        return
    target.depth_mask = camera.clear_depth
    target.color_mask = (camera.clear_color is not None,) * 4
    target.clear(*(camera.clear_color or (0.0, 0.0, 0.0, 0.0)), depth=1.0, viewport=viewport)
    target.depth_mask = True
    target.color_mask = (True,) * 4
