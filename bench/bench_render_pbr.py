"""PBR benchmarks: a 640x480 frame of the shadowed test scene (a cube floating over a ground,
tests/render/pbr_scenes.py) with every feature on, against today's lit path drawing the same
scene, and the cost of each feature (PBR shading, shadows, tone mapping) on its own. Headless
EGL (llvmpipe here): llvmpipe rasterises on threads of this process, so each frame is timed
in process CPU time until glFinish returns.

    .venv/bin/python bench/bench_render_pbr.py
"""

from __future__ import annotations

from _common import ROOT, record
from bench_render import finisher, frame_time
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
    return measured.cpu * 1e3


def bench_pbr_frame() -> None:
    lit = cpu_ms(pbr=False, shadows=False)
    shaded = cpu_ms(pbr=True, shadows=False, tone_mapping="none")
    toned = cpu_ms(pbr=True, shadows=False)
    full = cpu_ms(pbr=True)
    record("render.pbr.frame", full, "ms", "today's lit path, same scene", lit,
           {"size": f"{WIDTH}x{HEIGHT}", "clock": "process CPU time until glFinish",
            "renderer": "llvmpipe (EGL)", "shadows": "3 cascades of 1024^2, 3x3 PCF",
            "pbr_shading_ms": round(shaded - lit, 3),
            "tone_mapping_ms": round(toned - shaded, 3),
            "shadows_ms": round(full - toned, 3)})


if __name__ == "__main__":
    bench_pbr_frame()
