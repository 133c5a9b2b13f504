"""The bone overlay: a renderer pass drawing every bone of some instances as a line from its
parent's origin to its own, over the meshes (no depth test)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import moderngl
import numpy as np
from sinewy.render.graphics import DirectionalLight
from sinewy.render.shader import Shader

from .spawn import AssetInstance

_SHADERS = Path(str(resources.files("sinewy.anim") / "shaders"))


class BoneOverlay:
    """Renderer pass (``Renderer.drawers``): the bones of ``instances`` while ``enabled``."""

    def __init__(self, instances: list[AssetInstance] | None = None,
                 color: tuple[float, float, float, float] = (1.0, 0.85, 0.2, 1.0)) -> None:
        self.instances = list(instances or [])
        self.color = color
        self.enabled = True
        self.shader = Shader(_SHADERS / "bones.vert", _SHADERS / "bones.frag")
        self._segments = np.zeros((0, 3), np.float32)
        self._gl: dict[int, tuple[moderngl.Buffer, moderngl.VertexArray]] = {}

    def segments(self) -> np.ndarray:
        """``(2 * bones, 3)`` world-space line ends of every bone that has a parent."""
        ends = []
        for instance in self.instances:
            if instance.animator is None:
                continue
            nodes = instance.loaded.asset.nodes
            world = instance.transform.world @ instance.animator.world
            bones = np.flatnonzero(np.asarray(nodes.is_bone) & (np.asarray(nodes.parents) >= 0))
            pairs = np.stack([world[nodes.parents[bones], :3, 3], world[bones, :3, 3]], 1)
            ends.append(pairs.reshape(-1, 3))
        return (np.concatenate(ends) if ends else np.zeros((0, 3))).astype(np.float32)

    def prepare(self, ctx: moderngl.Context) -> None:
        """Gather this frame's bone lines."""
        self._segments = self.segments() if self.enabled else np.zeros((0, 3), np.float32)

    def draw(self, ctx: moderngl.Context, view_projection: np.ndarray,
             light: DirectionalLight) -> int:
        """Draw the lines on top of the frame; one draw call (none when empty)."""
        if not len(self._segments):
            return 0
        buffer, vao = self._vao(ctx, self._segments.nbytes)
        buffer.write(self._segments)
        program = self.shader.program(ctx)
        program["u_view_proj"].write(np.ascontiguousarray(view_projection.T, np.float32))
        program["u_color"].value = self.color
        ctx.disable(moderngl.DEPTH_TEST)
        vao.render(moderngl.LINES, vertices=len(self._segments))
        ctx.enable(moderngl.DEPTH_TEST)
        return 1

    def _vao(self, ctx: moderngl.Context, size: int
             ) -> tuple[moderngl.Buffer, moderngl.VertexArray]:
        cached = self._gl.get(id(ctx))
        if cached is None or cached[0].size < size:
            if cached is not None:
                cached[1].release()
                cached[0].release()
            buffer = ctx.buffer(reserve=max(size * 2, 1024), dynamic=True)
            vao = ctx.vertex_array(self.shader.program(ctx), [(buffer, "3f", "in_position")])
            cached = self._gl[id(ctx)] = (buffer, vao)
        return cached

    def release(self, ctx: moderngl.Context) -> None:
        """Free the GL objects made for ``ctx``."""
        cached = self._gl.pop(id(ctx), None)
        if cached is not None:
            cached[1].release()
            cached[0].release()
        self.shader.release(ctx)
