"""Skinned drawing in an App with the render plugin: the ``SkinnedDrawing`` resource holds the
skinned vertex stream of every spawned character and fills it each frame, as a pass the
renderer prepares before drawing (GPU compute, or numpy with ``AnimPlugin(skinning="cpu")``,
and where the context is older than OpenGL 4.3: no compute shaders).
"""

from __future__ import annotations

import warnings

import esper
import moderngl
from sinewy.core.app import App, Stage
from sinewy.render.system import Renderer

from .batch import PoseBatch
from .gpu import GpuSkinning
from .stream import CpuSkinning, SkinnedMeshes, SkinnedStream

COMPUTE_VERSION = 430  # the OpenGL version (moderngl's version_code) with compute shaders


class SkinnedDrawing:
    """Resource: the stream the spawned characters' ``VertexSlot``s lie in (a render
    ``VertexSource``) and the renderer pass that lays it out and skins it every frame."""

    def __init__(self, skinning: str = "gpu") -> None:
        self.skinning = skinning
        self.batch: PoseBatch | None = None
        self.stream: SkinnedStream | None = None

    @property
    def generation(self) -> int:
        """Changes whenever the stream's buffer is replaced."""
        return 0 if self.stream is None else self.stream.generation

    def vertex_buffer(self, ctx: moderngl.Context) -> moderngl.Buffer:
        """The skinned vertex buffer in ``ctx``."""
        return self._stream(ctx).vertex_buffer(ctx)

    def _stream(self, ctx: moderngl.Context) -> SkinnedStream:
        if self.stream is None:
            gpu = self.skinning == "gpu" and ctx.version_code >= COMPUTE_VERSION
            if self.skinning == "gpu" and not gpu:
                warnings.warn(f"sinewy-anim: the OpenGL context is {ctx.version_code // 100}."
                              f"{ctx.version_code // 10 % 10}, compute shaders need 4.3: "
                              "skinning with numpy instead (AnimPlugin(skinning='cpu') chooses "
                              "it without this warning)", RuntimeWarning, stacklevel=2)
            self.stream = (GpuSkinning if gpu else CpuSkinning)(ctx)
        return self.stream

    def prepare(self, ctx: moderngl.Context) -> None:
        """Lay the world's instances out (when they changed) and skin them for this frame."""
        batch = self.batch
        if batch is None:
            return
        instances = [i for _, i in esper.get_component(SkinnedMeshes)
                     if i.animator.batch is batch]
        stream = self._stream(ctx)
        stream.layout(batch, instances)
        stream.run(batch)

    def draw(self, ctx: moderngl.Context, view_projection: object, light: object) -> int:
        """Nothing of its own to draw (the renderer's submeshes draw the stream)."""
        return 0

    def release(self, ctx: moderngl.Context) -> None:
        """Free the stream's GL objects."""
        if self.stream is not None:
            self.stream.release()
            self.stream = None


def install(app: App, skinning: str) -> None:
    """Skinned drawing for ``app``: the ``SkinnedDrawing`` resource (kept if ``spawn_asset``
    made it already), added to the renderer's passes at startup."""
    if not app.has_resource(SkinnedDrawing):
        app.insert_resource(SkinnedDrawing(skinning))
    drawing = app.resource(SkinnedDrawing)
    drawing.skinning = skinning
    drawing.batch = app.resource(PoseBatch)

    def attach(app: App) -> None:
        """STARTUP: the renderer prepares the stream before its meshes every frame."""
        renderer = app.resource(Renderer)
        if drawing not in renderer.drawers:
            renderer.drawers.insert(0, drawing)

    app.add_system(attach, Stage.STARTUP)
