"""PBR benchmarks: a 640x480 frame of the shadowed test scene (a cube floating over a ground,
tests/render/pbr_scenes.py) with every feature on, against today's lit path drawing the same
scene, and the cost of each feature (PBR shading, shadows, tone mapping) on its own; and the
100-character crowd of ``anim.crowd.100`` (GPU skinning) with a shadow-casting sun against the
same crowd without shadows. Headless EGL (llvmpipe here): llvmpipe rasterises on threads of
this process, so each frame is timed in process CPU time until glFinish returns.

    .venv/bin/python bench/bench_render_pbr.py
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import moderngl
import numpy as np
from _common import ROOT, record
from bench_render import finisher, frame_time
from bench_skinning import KENNEY_FBX, converted
from sinewy.core.app import App
from sinewy.render.camera import Camera3D, spawn_camera
from sinewy.render.graphics import GameObject
from sinewy.render.lights import SunLight, spawn_light
from sinewy.render.material import Material
from sinewy.render.model import Model
from sinewy.render.pbr import PbrMaterial
from sinewy.render.plugin import RenderPlugin, RenderSettings
from sinewy.render.system import Renderer

WIDTH, HEIGHT = 640, 480


def scene(*, pbr: bool, shadows: bool = True, tone_mapping: str = "neutral"
          ) -> tuple[App, Renderer]:
    """The shadowed scene; ``pbr=False`` draws it with today's lit ``Material``s."""
    import sys

    sys.path.insert(0, str(ROOT / "tests" / "render"))
    import pbr_scenes

    app = App([RenderPlugin(WIDTH, HEIGHT, headless=True)], headless=True)
    app.insert_resource(RenderSettings(WIDTH, HEIGHT, headless=True, shadows=shadows,
                                       tone_mapping=tone_mapping))
    spawn_camera(app, Camera3D(fov_y=pbr_scenes.FOV_Y, clear_color=(0.3, 0.36, 0.45, 1)),
                 position=pbr_scenes.SHADOW_EYE, target=(0, 0, 0))
    spawn_light(app, SunLight(3.0), position=(0, 0, 0), target=pbr_scenes.SHADOW_SUN)
    kind = PbrMaterial if pbr else Material
    GameObject(app, Model.plane(12.0), kind((0.6, 0.6, 0.55)))
    GameObject(app, Model.cube(pbr_scenes.BOX_SIZE), kind((0.8, 0.3, 0.2), roughness=0.5),
               position=pbr_scenes.BOX_CENTRE)
    app.update()
    return app, app.resource(Renderer)


def cpu_ms(**options) -> float:
    """CPU milliseconds per frame (best round) of the scene with ``options``."""
    app, renderer = scene(**options)
    finish = finisher(renderer)
    measured = frame_time(app.update, finish, frames=10, repeat=5)
    app.shutdown()
    return measured.frame * 1e3


def bench_pbr_frame() -> None:
    lit = cpu_ms(pbr=False, shadows=False)
    shaded = cpu_ms(pbr=True, shadows=False, tone_mapping="none")
    toned = cpu_ms(pbr=True, shadows=False)
    full = cpu_ms(pbr=True)
    record("render.pbr.frame", full, "ms", "today's lit path, same scene", lit,
           {"size": f"{WIDTH}x{HEIGHT}", "clock": "process CPU time until glFinish",
            "renderer": "llvmpipe (EGL)", "shadows": "3 cascades of 1024^2, 4-tap PCF",
            "pbr_shading_ms": round(shaded - lit, 3),
            "tone_mapping_ms": round(toned - shaded, 3),
            "shadows_ms": round(full - toned, 3)})


def static_app(count: int = 10_000) -> tuple[App, Renderer]:
    """``count`` cubes sharing one model and material on a square grid (200 units wide), the
    camera low at one edge looking in, seeing 60 units far: a few hundred cubes in view."""
    app = App([RenderPlugin(WIDTH, HEIGHT, headless=True)], headless=True)
    app.insert_resource(RenderSettings(WIDTH, HEIGHT, headless=True, shadows=False))
    spawn_camera(app, Camera3D(far=60.0), position=(0.0, 4.0, 102.0), target=(0.0, 0.0, 80.0))
    spawn_light(app, SunLight(3.0), target=(-0.4, -1.0, -0.6))
    model, material = Model.cube(1.0), PbrMaterial((0.7, 0.5, 0.3))
    side = int(count ** 0.5)
    for k in range(count):
        GameObject(app, model, material, position=((k % side - side / 2) * 2.0, 0.0,
                                                   (k // side - side / 2) * 2.0))
    app.update()
    return app, app.resource(Renderer)


def bench_static() -> None:
    app, renderer = static_app()
    finish = finisher(renderer)

    def draw() -> None:
        """A frame's drawing (the world matrices, computed once, as they are)."""
        with app.use_world(), renderer.context.use():
            renderer.draw()

    ours = frame_time(draw, finish, frames=5, repeat=3)
    meshes = renderer.meshes
    (group,) = meshes.groups
    drawn = renderer.draw_calls

    def one_draw_each() -> None:
        """The same drawing with one draw call per instance (same shader, no culling)."""
        with app.use_world(), renderer.context.use():
            ctx = renderer.context.ctx
            renderer.context.begin_frame()
            renderer.context.framebuffer.clear(0.0, 0.0, 0.0, 1.0)
            ctx.enable(moderngl.DEPTH_TEST)
            meshes.prepare(ctx)
            meshes._draw(ctx, group, view_projection, renderer.light,
                         np.stack([np.arange(len(group.rows)), np.ones(len(group.rows), int)], 1))

    with app.use_world():
        camera = renderer.cameras()[0]
    view_projection = camera_matrix(app, camera)
    theirs = frame_time(one_draw_each, finish, frames=2, repeat=2)
    record("render.static.10k", ours.frame * 1e3, "ms", "one draw call per instance",
           theirs.frame * 1e3, {"instances": len(group.rows), "size": f"{WIDTH}x{HEIGHT}",
                              "draw_calls": drawn, "clock": "process CPU time until glFinish",
                              "measures": "drawing only (world matrices computed once)",
                              "culling": "bounding spheres against the view's planes"})
    app.shutdown()


def camera_matrix(app: App, entry: tuple) -> object:
    """The view-projection of the (entity, camera) ``entry`` for the frame size."""
    import esper
    from sinewy.render.camera import camera_view
    from sinewy.render.transform import Transform

    entity, camera = entry
    with app.use_world():
        world = esper.component_for_entity(entity, Transform).world
    return camera.view_projection(camera_view(world), (0, 0, WIDTH, HEIGHT))


def crowd_cpu_ms(path: Path, *, shadows: bool, count: int = 100) -> float:
    """CPU milliseconds per frame of ``anim.crowd.100``'s crowd under a sun (casting shadows
    or not)."""
    from sinewy.anim import AnimPlugin, spawn_asset
    from sinewy.core.assets import load_asset

    app = App([RenderPlugin(WIDTH, HEIGHT, headless=True), AnimPlugin()], headless=True)
    app.insert_resource(RenderSettings(WIDTH, HEIGHT, headless=True, shadows=shadows))
    spawn_camera(app, Camera3D(far=500.0), position=(0.0, 25.0, 60.0), target=(0.0, 0.0, -10.0))
    spawn_light(app, SunLight(3.0), target=(-0.4, -1.0, -0.6))
    GameObject(app, Model.plane(200.0), PbrMaterial((0.35, 0.36, 0.32)))
    duration = load_asset(path).clips[0].duration
    for k in range(count):
        spawn_asset(app, path, position=((k % 10) * 4.0 - 18.0, 0.0, -(k // 10) * 4.0),
                    clip=0, time=duration * k / count)
    app.update()
    measured = frame_time(app.update, finisher(app.resource(Renderer)), frames=10, repeat=3)
    app.shutdown()
    return measured.frame * 1e3


def bench_crowd_shadows() -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = converted(KENNEY_FBX, Path(folder))
        shadowed = crowd_cpu_ms(path, shadows=True)
        plain = crowd_cpu_ms(path, shadows=False)
    record("anim.crowd.100.shadows", 1e3 / shadowed, "fps", "the same crowd without shadows",
           1e3 / plain, {"characters": 100, "size": f"{WIDTH}x{HEIGHT}", "skinning": "gpu",
                         "clock": "process CPU time until glFinish",
                         "goal": "ratio >= 1 / 1.5 (within 1.5x of no shadows)"})


if __name__ == "__main__":
    bench_pbr_frame()
    bench_static()
    bench_crowd_shadows()
