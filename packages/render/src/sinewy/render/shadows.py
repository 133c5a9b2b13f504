"""Shadow maps: cascades for the first shadow-casting sun, one map per shadow-casting spot,
all tiles of one depth atlas, rendered before each 3D camera draws and sampled by
``pbr.frag`` with PCF: one hardware 2x2 comparison (``shadow_taps=1``), or four of them half
a texel apart (``shadow_taps=4``: a 3x3 texel tent, softer, about three times the cost).

A sun's cascades split the camera's view, out to ``shadow_distance``, into slices whose
bounding spheres each get an orthographic map snapped to whole texels (the shadow does not
swim as the camera moves). Casters are every opaque (and masked) object: the renderers draw
them again with a depth-only shader from the vertex buffers they draw from, so a skinned
character casts from the GPU-skinned stream, skinned once. Acne is held off by
``shadow_bias``: a slope-scaled depth offset in the depth pass and a receiver offset along
its normal, both in texels of the map (so the same in every cascade), small enough that
contact shadows stay attached.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import moderngl
import numpy as np
from sinewy.core.math import look_at, orthographic, perspective

MAX_SHADOW_LAYERS = 8  # as pbr.frag's MAX_SHADOW_LAYERS
_COLUMNS, _ROWS = 4, 2  # the atlas's tiles
_BACK = 50.0  # how far behind a cascade (towards the sun) casters are looked for


@dataclass
class ShadowSettings:
    """``RenderSettings``' shadow fields: ``shadows`` on or off, ``shadow_size`` (pixels of
    one map), ``shadow_cascades`` (1..4) out to ``shadow_distance`` (world units from the
    camera), ``shadow_bias`` (in shadow texels: the receiver's offset along its normal, and
    the casters' slope-scaled depth offset), ``shadow_taps`` (PCF: 1 or 4 comparisons)."""

    shadows: bool = True
    shadow_size: int = 1024
    shadow_cascades: int = 2
    shadow_distance: float = 40.0
    shadow_bias: float = 1.5
    shadow_taps: int = 1

    def __post_init__(self) -> None:
        if not 16 <= int(self.shadow_size) <= 4096:
            raise ValueError(f"RenderSettings shadow_size {self.shadow_size!r}: expected "
                             "16..4096 pixels")
        if not 1 <= int(self.shadow_cascades) <= 4:
            raise ValueError(f"RenderSettings shadow_cascades {self.shadow_cascades!r}: "
                             "expected 1..4")
        if self.shadow_taps not in (1, 4):
            raise ValueError(f"RenderSettings shadow_taps {self.shadow_taps!r}: expected 1 or 4")
        for name in ("shadow_distance", "shadow_bias"):
            value = float(getattr(self, name))
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"RenderSettings {name} {getattr(self, name)!r}: expected a "
                                 "finite number >= 0")
            setattr(self, name, value)


def cascade_spheres(view_projection: np.ndarray, near: float, far: float, distance: float,
                    count: int) -> list[tuple[np.ndarray, float]]:
    """(centre, radius) bounding each of ``count`` slices of the camera's view from ``near``
    to ``min(far, distance)``, split between even and logarithmic steps."""
    corners = np.array([(x, y, z, 1.0) for z in (-1, 1) for y in (-1, 1) for x in (-1, 1)])
    world = corners @ np.linalg.inv(np.asarray(view_projection, np.float64)).T
    world = world[:, :3] / world[:, 3:]
    near_c, far_c = world[:4], world[4:]
    end = min(far, distance)
    steps = np.arange(count + 1) / count
    splits = 0.7 * near * (end / near) ** steps + 0.3 * (near + (end - near) * steps)
    spheres = []
    for a, b in itertools.pairwise(splits):
        points = np.concatenate([near_c + (far_c - near_c) * (d - near) / (far - near)
                                 for d in (a, b)])
        centre = points.mean(axis=0)
        spheres.append((centre, float(np.linalg.norm(points - centre, axis=1).max())))
    return spheres


def sun_matrix(direction: np.ndarray, centre: np.ndarray, radius: float,
               size: int) -> np.ndarray:
    """World -> clip of an orthographic map of the sphere (``centre``, ``radius``) seen along
    ``direction``, snapped to whole texels."""
    up = (0.0, 1.0, 0.0) if abs(direction[1]) < 0.99 else (0.0, 0.0, 1.0)
    eye = centre - direction * (radius + _BACK)
    matrix = (orthographic(-radius, radius, -radius, radius, 0.0, 2 * radius + _BACK)
              @ look_at(eye, centre, up)).astype(np.float64)
    origin = matrix[:2, 3] * size / 2  # where the world origin lands, in texels
    matrix[:2, 3] += (np.round(origin) - origin) * 2 / size
    return matrix


def spot_matrix(position: np.ndarray, direction: np.ndarray, outer_angle: float,
                reach: float) -> np.ndarray:
    """World -> clip of a spot light's perspective map."""
    up = (0.0, 1.0, 0.0) if abs(direction[1]) < 0.99 else (0.0, 0.0, 1.0)
    fov = min(2 * outer_angle + 0.05, np.pi - 0.01)
    return (perspective(fov, 1.0, 0.05, reach) @ look_at(position, position + direction, up)
            ).astype(np.float64)


class Shadows:
    """The depth atlas and the shadow part of the ``Lighting`` block, made each camera."""

    def __init__(self) -> None:
        self._gpu: dict[int, tuple[moderngl.Context, moderngl.Texture, moderngl.Framebuffer]] = {}

    def atlas(self, ctx: moderngl.Context, size: int) -> tuple[moderngl.Texture,
                                                                moderngl.Framebuffer]:
        """The depth atlas of ``ctx`` (``size`` per tile) and its framebuffer."""
        cached = self._gpu.get(id(ctx))
        want = (size * _COLUMNS, size * _ROWS)
        if cached is None or cached[0] is not ctx or cached[1].size != want:
            self.release(ctx)
            texture = ctx.depth_texture(want)
            texture.compare_func = "<="
            texture.filter = (moderngl.LINEAR, moderngl.LINEAR)
            texture.repeat_x = texture.repeat_y = False
            cached = (ctx, texture, ctx.framebuffer(depth_attachment=texture))
            self._gpu[id(ctx)] = cached
        return cached[1], cached[2]

    def layers(self, lights: list[tuple[int, object, np.ndarray]], settings: ShadowSettings,
               view_projection: np.ndarray, near: float, far: float
               ) -> list[tuple[int, np.ndarray, float, float]]:
        """(light slot, world -> clip, constant and per-distance normal offset) of every map:
        ``lights`` are (slot, light, world matrix) of the shadow casters."""
        from sinewy.render.lights import SunLight

        out: list[tuple[int, np.ndarray, float, float]] = []
        size = int(settings.shadow_size)
        sun_done = False
        for slot, light, world in lights:
            direction = -world[:3, 2] / max(float(np.linalg.norm(world[:3, 2])), 1e-12)
            if isinstance(light, SunLight):
                if sun_done:
                    continue
                sun_done = True
                for centre, radius in cascade_spheres(view_projection, near, far,
                                                      settings.shadow_distance,
                                                      int(settings.shadow_cascades)):
                    if len(out) < MAX_SHADOW_LAYERS:
                        texel = 2 * radius / size
                        out.append((slot, sun_matrix(direction, centre, radius, size),
                                    settings.shadow_bias * texel, 0.0))
            elif len(out) < MAX_SHADOW_LAYERS:
                reach = light.range if light.range > 0 else settings.shadow_distance
                per_distance = 2 * np.tan(min(light.outer_angle + 0.025, 1.55)) / size
                out.append((slot, spot_matrix(world[:3, 3], direction, light.outer_angle,
                                              reach), 0.0, settings.shadow_bias * per_distance))
        return out

    def render(self, ctx: moderngl.Context, layers: list[tuple[int, np.ndarray, float, float]],
               block: np.ndarray, settings: ShadowSettings, drawers: tuple) -> int:
        """Draw every layer's casters into its atlas tile and write the layers into the
        Lighting ``block`` (its shadow rows); returns the draw calls."""
        from sinewy.render.lights import SHADOW_ROWS

        rows = {name: block[start:start + count] for name, (start, count) in SHADOW_ROWS.items()}
        for name in rows:
            rows[name][:] = 0.0
        rows["light"][:, 0] = -1.0
        block[3, 3] = settings.shadow_taps
        if not layers:  # the atlas is made (and bound) only when something casts
            return 0
        size = int(settings.shadow_size)
        texture, framebuffer = self.atlas(ctx, size)
        texture.use(SHADOW_UNIT)
        framebuffer.use()
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)
        ctx.polygon_offset = (settings.shadow_bias, settings.shadow_bias)
        calls = 0
        matrices = rows["matrix"].reshape(MAX_SHADOW_LAYERS, 4, 4)
        for index, (slot, matrix, offset, per_distance) in enumerate(layers):
            column, row = index % _COLUMNS, index // _COLUMNS
            framebuffer.viewport = (column * size, row * size, size, size)
            framebuffer.clear(depth=1.0, viewport=framebuffer.viewport)
            for drawer in drawers:
                if hasattr(drawer, "draw_depth"):
                    calls += drawer.draw_depth(ctx, matrix.astype(np.float32))
            tile = np.diag([0.5 / _COLUMNS, 0.5 / _ROWS, 0.5, 1.0])
            tile[:3, 3] = ((column + 0.5) / _COLUMNS, (row + 0.5) / _ROWS, 0.5)
            matrices[index] = (tile @ matrix).T  # column-major for GLSL
            inset = 1.5 / size  # the PCF taps stay inside the tile
            rows["tile"][index] = (column / _COLUMNS + inset / _COLUMNS,
                                   row / _ROWS + inset / _ROWS,
                                   (column + 1) / _COLUMNS - inset / _COLUMNS,
                                   (row + 1) / _ROWS - inset / _ROWS)
            rows["bias"][index, :2] = offset, per_distance
            light = rows["light"][slot]
            if light[0] < 0:
                light[:2] = index, 0
            light[1] += 1
        ctx.polygon_offset = (0.0, 0.0)
        return calls

    def release(self, ctx: moderngl.Context) -> None:
        """Free the atlas of ``ctx``."""
        cached = self._gpu.pop(id(ctx), None)
        if cached is not None:
            cached[2].release()
            cached[1].release()


SHADOW_UNIT = 7  # the texture unit of pbr.frag's u_shadow_atlas
