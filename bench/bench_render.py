"""Render benchmarks: instanced sprites vs one draw call per sprite, vectorised transforms vs a
Python loop, and headless frames per second. Runs on the headless EGL context (llvmpipe here);
every frame is timed in process CPU time until glFinish returns, so the driver's raster threads
are counted (wall time in the params).

    .venv/bin/python bench/bench_render.py
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import moderngl
import numpy as np
from _common import Timing, best_time, record
from pyglm import glm
from sinewy.core.app import App, Stage
from sinewy.core.math import quat_from_axis_angle, trs_compose
from sinewy.render.camera import Camera2D, Camera3D, spawn_camera
from sinewy.render.graphics import GameObject
from sinewy.render.material import Material, Texture
from sinewy.render.model import Model
from sinewy.render.plugin import RenderPlugin
from sinewy.render.shader import SHADER_DIR
from sinewy.render.sprites import BLOCK, DRAW_CHUNK, Sprite, Sprites, SpriteSheet
from sinewy.render.system import Renderer
from sinewy.render.transform import Transforms

WIDTH, HEIGHT = 640, 480
SPRITE_SIZE = 12  # pixels: 10k sprites cover the 640x480 frame about 4.7 times
DT = np.float32(1 / 60)

# The reference path: one sprite per draw call, its values in uniforms.
SINGLE_SPRITE_VERT = """
#version 430
in vec2 in_corner;
uniform mat4 u_view_proj;
uniform vec4 u_position_rotation;
uniform vec4 u_scale_frame;
uniform vec4 u_sprite_color;
uniform ivec2 u_grid;
out vec2 v_uv;
out vec4 v_color;
void main() {
    float c = cos(u_position_rotation.z), n = sin(u_position_rotation.z);
    vec2 p = in_corner * u_scale_frame.xy;
    p = vec2(c * p.x - n * p.y, n * p.x + c * p.y) + u_position_rotation.xy;
    gl_Position = u_view_proj * vec4(p, 0.0, 1.0);
    int frame = int(u_scale_frame.z) % (u_grid.x * u_grid.y);
    vec2 cell = 1.0 / vec2(u_grid), corner = in_corner + 0.5;
    v_uv = vec2((float(frame % u_grid.x) + corner.x) * cell.x,
                1.0 - (float(frame / u_grid.x) + 1.0 - corner.y) * cell.y);
    v_color = u_sprite_color;
}
"""


def sheet() -> SpriteSheet:
    pixels = np.random.default_rng(0).integers(0, 256, (32, 64, 4), dtype=np.uint8)
    return SpriteSheet(Texture(pixels, filter="nearest"), 4, 2)


@dataclass
class FrameTime:
    """Seconds per frame: ``frame`` the whole frame until the GL work is finished, in process CPU
    time (every thread, llvmpipe's included; a ``Timing``, its wall time along), ``submit`` the
    wall time until the frame function returned (the driver still drawing on its threads)."""

    frame: Timing
    submit: float


def frame_time(frame: Callable[[], None], finish: Callable[[], None], frames: int = 10,
               repeat: int = 5) -> FrameTime:
    """Time ``frame`` followed by ``finish`` (glFinish: llvmpipe has drawn everything), so the
    driver's vertex, raster and fragment work is counted; best of ``repeat`` rounds."""
    submitted: list[float] = []

    def one() -> None:
        start = time.perf_counter()
        frame()
        submitted.append(time.perf_counter() - start)
        finish()

    timing = best_time(one, repeat=repeat, number=frames, setup=finish)
    return FrameTime(timing, min(submitted))


def sprite_app(
    count: int, size: float = SPRITE_SIZE
) -> tuple[App, Renderer, Callable[[App], None]]:
    """A headless App with ``count`` sprites of ``size`` pixels moving, turning and animating
    each fixed step (the UPDATE system is returned too)."""
    app = App(plugins=[RenderPlugin(WIDTH, HEIGHT)], headless=True)
    app.spawn(Camera2D(clear_color=(0.1, 0.1, 0.1, 1)))
    the_sheet = sheet()
    rng = np.random.default_rng(1)
    for _ in range(count):
        app.spawn(Sprite(the_sheet, position=rng.uniform((0, 0), (WIDTH, HEIGHT)), scale=size,
                         frame=int(rng.integers(8)), rotation=rng.uniform(0, 6.28)))
    velocity = rng.uniform(-60, 60, (count, 2)).astype(np.float32)

    def move(app: App) -> None:
        table = app.resource(Sprites).batch(the_sheet).table
        position = table.position
        position += velocity * DT
        np.mod(position, (WIDTH, HEIGHT), out=position)
        table.rotation[:] += DT
        table.frame[:] = (table.frame + 1) % 8

    app.add_system(move, Stage.UPDATE)
    app.update()  # start up and bind every sprite
    return app, app.resource(Renderer), move


class SingleSprites:
    """The baseline: sprites as Python objects, updated one by one, one draw call each."""

    def __init__(self, renderer: Renderer, count: int) -> None:
        ctx = renderer.context.ctx
        rng = np.random.default_rng(1)
        self.sprites = [
            [*rng.uniform((0, 0), (WIDTH, HEIGHT)), rng.uniform(0, 6.28), float(rng.integers(8)),
             *rng.uniform(-60, 60, 2)]
            for _ in range(count)
        ]
        self.sheet = sheet()
        self.renderer = renderer
        with renderer.context.use():
            fragment = (SHADER_DIR / "sprite.frag").read_text()
            self.program = ctx.program(vertex_shader=SINGLE_SPRITE_VERT, fragment_shader=fragment)
            corners = np.array([[-0.5, -0.5], [0.5, -0.5], [-0.5, 0.5], [0.5, 0.5]], np.float32)
            self.quad = ctx.buffer(corners.tobytes())
            self.vao = ctx.vertex_array(self.program, [(self.quad, "2f", "in_corner")])
        camera = Camera2D()
        self.view_projection = camera.view_projection(np.eye(4, dtype=np.float32),
                                                      (0, 0, WIDTH, HEIGHT))

    def frame(self) -> None:
        context, program, dt = self.renderer.context, self.program, float(DT)
        with context.use():
            ctx = context.ctx
            context.begin_frame()
            context.framebuffer.clear(0.1, 0.1, 0.1, 1.0)
            ctx.enable(moderngl.BLEND)
            program["u_view_proj"].write(np.ascontiguousarray(self.view_projection.T).tobytes())
            program["u_grid"].value = (self.sheet.columns, self.sheet.rows)
            self.sheet.texture.texture(ctx).use(0)
            position_rotation = program["u_position_rotation"]
            scale_frame, color = program["u_scale_frame"], program["u_sprite_color"]
            for sprite in self.sprites:
                sprite[0] = (sprite[0] + sprite[4] * dt) % WIDTH
                sprite[1] = (sprite[1] + sprite[5] * dt) % HEIGHT
                sprite[2] += dt
                sprite[3] = (sprite[3] + 1) % 8
                position_rotation.value = (sprite[0], sprite[1], sprite[2], 0.0)
                scale_frame.value = (SPRITE_SIZE, SPRITE_SIZE, sprite[3], 0.0)
                color.value = (1.0, 1.0, 1.0, 1.0)
                self.vao.render(moderngl.TRIANGLE_STRIP, vertices=4)


def finisher(renderer: Renderer) -> Callable[[], None]:
    def finish() -> None:
        with renderer.context.use():
            renderer.context.ctx.finish()

    return finish


def bench_sprites() -> None:
    count, baseline_count = 10_000, 1_000
    app, renderer, move = sprite_app(count)
    finish = finisher(renderer)
    ours = frame_time(app.update, finish)
    calls = renderer.draw_calls

    def update_and_pack() -> None:  # the frame without the driver's draw call
        with app.use_world(), renderer.context.use():
            move(app)
            renderer.sprites.prepare(renderer.context.ctx)

    packing = frame_time(update_and_pack, finish)
    single = SingleSprites(renderer, baseline_count)
    baseline = frame_time(single.frame, finish, frames=3, repeat=3).frame * count / baseline_count
    app.shutdown()
    # The same frame with sprites too small to cover a pixel: what is left is the per-vertex and
    # per-triangle work; the difference is the fill (rasterising, texturing, blending).
    tiny_app, tiny_renderer, _ = sprite_app(count, size=0.25)
    tiny = frame_time(tiny_app.update, finisher(tiny_renderer))
    tiny_app.shutdown()
    record("render.sprites.10k", ours.frame * 1e3, "ms", "one draw call per sprite",
           baseline * 1e3,
           {"sprites": count, "size": f"{WIDTH}x{HEIGHT}", "sprite_px": SPRITE_SIZE,
            "blend": "alpha", "texture": "64x32 RGBA sheet, nearest", "draw_calls": calls,
            "sprites_per_draw": DRAW_CHUNK, "quads_per_instance": BLOCK,
            "baseline_sprites": baseline_count, "baseline_scaled": f"x{count // baseline_count}",
            "measures": "app.update() (vectorised move + pack + 1 buffer write + draws) then"
                        " glFinish: the frame is drawn; baseline also finished",
            "goal_ms": 4,
            "submit_ms": round(ours.submit * 1e3, 3),
            "update_and_pack_ms": round(packing.submit * 1e3, 3),
            "tiny_sprites_ms": round(tiny.frame * 1e3, 3),
            "tiny_sprite_px": 0.25,
            "renderer": "llvmpipe (EGL), its default threads (one per CPU)"})


def scene_app(count: int, depth: int) -> tuple[App, Renderer, list, np.ndarray]:
    """1000 cubes in a tree of ``depth`` levels, every node turning each frame."""
    app = App(plugins=[RenderPlugin(WIDTH, HEIGHT)], headless=True)
    spawn_camera(app, Camera3D(far=500), position=(0, 30, 80), target=(0, 0, 0))
    model, material = Model.cube(0.5), Material(color=(0.8, 0.6, 0.3))
    rng = np.random.default_rng(2)
    objects: list[GameObject] = []
    per_level = count // depth
    for level in range(depth):
        for i in range(per_level):
            parent = None if level == 0 else objects[(level - 1) * per_level + i % per_level]
            objects.append(GameObject(app, model, material, position=rng.uniform(-3, 3, 3),
                                      scale=0.9, parent=parent))
    angles = rng.uniform(0, 6.28, len(objects)).astype(np.float32)
    app.update()
    return app, app.resource(Renderer), objects, angles


def bench_scene() -> None:
    count, depth = 1000, 4
    app, renderer, objects, angles = scene_app(count, depth)
    table = app.resource(Transforms).table

    rows = np.array([table.row(o.entity) for o in objects])  # depth order
    axes = np.broadcast_to(np.array([0, 1, 0], np.float32), (len(rows), 3))

    def turn() -> None:
        angles[:] += DT
        table.rotation[rows] = quat_from_axis_angle(axes, angles)

    def ours() -> None:
        turn()
        with app.use_world(), renderer.context.use():
            renderer.render(1.0)

    parent_index = {id(o.transform): k for k, o in enumerate(objects)}
    parents = [parent_index.get(id(o.transform.parent), -1) for o in objects]

    def baseline() -> None:
        turn()
        worlds: list[np.ndarray] = []
        position, rotation, scale = table.position, table.rotation, table.scale
        for k, row in enumerate(rows):
            local = trs_compose(position[row], rotation[row], scale[row])
            worlds.append(local if parents[k] < 0 else worlds[parents[k]] @ local)
        table.world[rows] = np.stack(worlds)
        with app.use_world(), renderer.context.use():
            renderer.draw(1.0)

    def glm_baseline() -> None:
        """The realistic best per-node alternative: PyGLM matrices, one node at a time."""
        turn()
        worlds: list[glm.mat4] = []
        for k, row in enumerate(rows):
            x, y, z, w = table.rotation[row].tolist()
            local = (glm.translate(glm.vec3(*table.position[row].tolist()))
                     * glm.mat4_cast(glm.quat(w, x, y, z))
                     * glm.scale(glm.vec3(*table.scale[row].tolist())))
            worlds.append(local if parents[k] < 0 else worlds[parents[k]] * local)
        # glm is column-major: its flat storage is the transpose of our row-major matrices
        flat = np.frombuffer(b"".join(m.to_bytes() for m in worlds), np.float32)
        table.world[rows] = flat.reshape(-1, 4, 4).transpose(0, 2, 1)
        with app.use_world(), renderer.context.use():
            renderer.draw(1.0)

    finish = finisher(renderer)
    value = frame_time(ours, finish)
    assert renderer.draw_calls == 1
    start = angles.copy()
    ours()
    ours_world = table.world[rows].copy()
    angles[:] = start
    glm_baseline()
    np.testing.assert_allclose(table.world[rows], ours_world, atol=1e-4)  # the same work
    reference = frame_time(baseline, finish, frames=5, repeat=3)
    glm_reference = frame_time(glm_baseline, finish, frames=5, repeat=3)
    measures = {"meshes": count, "tree_depth": depth, "trees": count // depth,
                "draw_calls": renderer.draw_calls,
                "submit_ms": round(value.submit * 1e3, 3),
                "measures": "a frame: set 1000 rotations, world matrices, one instanced draw,"
                            " then glFinish; baselines draw the same way"}
    record("render.scene.1k", value.frame * 1e3, "ms", "world matrices in a Python loop",
           reference.frame * 1e3, measures)
    record("render.scene.1k.pyglm", value.frame * 1e3, "ms", "PyGLM matrices per node",
           glm_reference.frame * 1e3, measures)
    app.shutdown()


def bench_headless_frame() -> None:
    count = 1000
    app, renderer, _ = sprite_app(count)
    finish = finisher(renderer)

    def full_frame() -> None:
        app.update()
        finish()

    value = best_time(full_frame, repeat=5, number=10)
    single = SingleSprites(renderer, count)

    def single_frame() -> None:
        single.frame()
        finish()

    baseline = best_time(single_frame, repeat=3, number=5)
    record("render.headless.frame", value * 1e3, "ms/frame", "one draw call per sprite",
           baseline * 1e3,
           {"sprites": count, "size": f"{WIDTH}x{HEIGHT}", "fps": round(1 / value, 1),
            "baseline_fps": round(1 / baseline, 1), "renderer": "llvmpipe (EGL)",
            "measures": "whole frame until GL finished"})
    app.shutdown()


if __name__ == "__main__":
    bench_sprites()
    bench_scene()
    bench_headless_frame()
