"""Known PBR scenes (each a game ``setup(app)``) and the geometry the BRDF check needs."""

from __future__ import annotations

import numpy as np
from sinewy.core.app import App, Stage
from sinewy.render.camera import Camera3D, spawn_camera
from sinewy.render.graphics import GameObject
from sinewy.render.lights import PointLight, Sky, SunLight, spawn_light
from sinewy.render.material import Texture
from sinewy.render.model import Model
from sinewy.render.pbr import PbrMaterial
from sinewy.render.plugin import RenderSettings

GRID = 4  # metallic along x (0..1), roughness along y (0..1 from the bottom row)
TILE = 1.0  # tile side (world units); tiles sit in z = 0 with gaps of GAP
GAP = 0.25
EYE = (0.0, 0.0, 6.0)
LIGHT = (0.6, 0.9, 2.5)
LIGHT_CANDELA = 12.0
SUN_LUX = 1.5
SUN_DIRECTION = (-0.3, -0.4, -1.0)
BASE_SRGB = (200, 120, 60)  # the grid's base colour texture (sRGB)
FOV_Y = np.radians(60.0)


def quad(size: float = TILE) -> Model:
    """A square in z = 0 facing +Z, uv (0, 0) at its bottom-left: u along +x, v along +y."""
    h = size / 2
    return Model({"position": [(-h, -h, 0), (h, -h, 0), (h, h, 0), (-h, h, 0)],
                  "normal": [(0, 0, 1)] * 4, "uv": [(0, 0), (1, 0), (1, 1), (0, 1)]},
                 np.array([0, 1, 2, 0, 2, 3], np.uint32), name="quad")


def tile_centre(column: int, row: int) -> tuple[float, float]:
    """World (x, y) of the grid's tile ``column`` (metallic), ``row`` (roughness)."""
    step = TILE + GAP
    return ((column - (GRID - 1) / 2) * step, (row - (GRID - 1) / 2) * step)


def grid_values(column: int, row: int) -> tuple[float, float]:
    """(metallic, roughness) of a tile; roughness starts at 0.15 (a mirror shows no light)."""
    return column / (GRID - 1), 0.15 + 0.85 * row / (GRID - 1)


def lit_setup(app: App, *, sky: float = 0.0) -> None:
    """Camera at EYE looking down -Z, a point light and a sun, the sky times ``sky``."""
    def untoned(app: App) -> None:
        app.resource(RenderSettings).tone_mapping = "none"

    app.add_system(untoned, Stage.STARTUP)
    app.insert_resource(Sky(intensity=sky))
    spawn_camera(app, Camera3D(fov_y=FOV_Y, clear_color=(0, 0, 0, 1)), position=EYE,
                 target=(0, 0, 0))
    spawn_light(app, PointLight(LIGHT_CANDELA), position=LIGHT)
    spawn_light(app, SunLight(SUN_LUX), position=(0, 0, 0), target=SUN_DIRECTION)


def material_grid(app: App) -> None:
    """GRID x GRID quads, metallic x roughness, base colour from an sRGB texture; no sky, no
    tone mapping (the BRDF check's scene)."""
    lit_setup(app)
    texture = Texture(np.array([[(*BASE_SRGB, 255)]], np.uint8), filter="nearest")
    model = quad()
    for column in range(GRID):
        for row in range(GRID):
            metallic, roughness = grid_values(column, row)
            GameObject(app, model, PbrMaterial(base_color_texture=texture, metallic=metallic,
                                               roughness=roughness),
                       position=(*tile_centre(column, row), 0.0))


def bumps(size: int = 64, cells: int = 4) -> np.ndarray:
    """A normal map (sRGB-free RGB) of ``cells`` x ``cells`` slopes: the normal tilted along
    +u in the left half of each cell and along +v in the right half."""
    pixels = np.zeros((size, size, 4), np.uint8)
    u = (np.arange(size) + 0.5) / size * cells % 1.0
    tilt = np.where(u < 0.5, 1, 0)
    normal = np.zeros((size, size, 3))
    normal[..., 0] = 0.6 * tilt[None, :]
    normal[..., 1] = 0.6 * (1 - tilt[None, :])
    normal[..., 2] = 0.8
    pixels[..., :3] = np.round((normal * 0.5 + 0.5) * 255)
    pixels[..., 3] = 255
    return pixels


def normal_mapped(app: App) -> None:
    """A rough grey quad with the ``bumps`` normal map, lit by the point light and sun."""
    lit_setup(app)
    GameObject(app, quad(4.0), PbrMaterial(base_color=(0.6, 0.6, 0.6), roughness=0.6,
                                           normal_texture=Texture(bumps(), filter="nearest")))


def spheres(app: App) -> None:
    """The look of the materials: a grid of spheres (metallic x roughness) under the default
    sky and tone mapping, with a glowing one."""
    spawn_camera(app, Camera3D(fov_y=FOV_Y, clear_color=(0.3, 0.36, 0.45, 1)), position=EYE,
                 target=(0, 0, 0))
    spawn_light(app, SunLight(3.0), position=(0, 0, 0), target=(-0.5, -0.6, -1.0))
    model = Model.sphere(0.5, 32, 16)
    for column in range(GRID):
        for row in range(GRID):
            metallic, roughness = grid_values(column, row)
            GameObject(app, model, PbrMaterial((0.9, 0.45, 0.2), metallic, roughness),
                       position=(*tile_centre(column, row), 0.0))


def alpha(app: App) -> None:
    """Alpha MASK (a checker cut out at 0.5) and BLEND (three overlapping glass panes at
    different depths, drawn back to front) in front of an opaque wall."""
    spawn_camera(app, Camera3D(fov_y=FOV_Y, clear_color=(0.1, 0.1, 0.12, 1)), position=EYE,
                 target=(0, 0, 0))
    spawn_light(app, SunLight(3.0), position=(0, 0, 0), target=(-0.2, -0.3, -1.0))
    GameObject(app, quad(8.0), PbrMaterial((0.5, 0.5, 0.5)), position=(0, 0, -1.0))
    checker = np.zeros((8, 8, 4), np.uint8)
    checker[..., :3] = 255
    checker[..., 3] = np.where((np.add.outer(np.arange(8), np.arange(8)) % 2) == 0, 255, 60)
    GameObject(app, quad(2.0), PbrMaterial((0.2, 0.8, 0.3), base_color_texture=Texture(
        checker, filter="nearest"), alpha_mode="mask", double_sided=True), position=(-1.6, 0, 0))
    for i, color in enumerate(((1.0, 0.2, 0.2, 0.5), (0.2, 0.4, 1.0, 0.5), (1.0, 1.0, 0.2, 0.5))):
        GameObject(app, quad(1.6), PbrMaterial(color, roughness=0.3, alpha_mode="blend"),
                   position=(0.6 + 0.5 * i, 0.4 * i - 0.4, 1.6 - 0.8 * i))  # near first


SHADOW_EYE = (0.0, 6.0, 7.0)
SHADOW_SUN = (0.35, -1.0, 0.25)  # the direction the sun's light travels
BOX_CENTRE, BOX_SIZE = (0.0, 1.5, 0.0), 1.0


def shadowed(app: App, *, sun: float = 3.0, shadows: bool = True, bias: float | None = None
             ) -> None:
    """A unit cube floating above a ground plane, lit by a sun (``sun`` lux) and the sky: its
    shadow lies where the sun's rays through the cube meet the ground."""

    def configure(app: App) -> None:
        settings = app.resource(RenderSettings)
        settings.shadows = shadows
        if bias is not None:
            settings.shadow_bias = bias

    app.add_system(configure, Stage.STARTUP)
    spawn_camera(app, Camera3D(fov_y=FOV_Y, clear_color=(0.3, 0.36, 0.45, 1)),
                 position=SHADOW_EYE, target=(0, 0, 0))
    spawn_light(app, SunLight(sun), position=(0, 0, 0), target=SHADOW_SUN)
    GameObject(app, Model.plane(12.0), PbrMaterial((0.6, 0.6, 0.55)))
    GameObject(app, Model.cube(BOX_SIZE), PbrMaterial((0.8, 0.3, 0.2), roughness=0.5),
               position=BOX_CENTRE)


def character(app: App, path, *, shadows: bool = True) -> None:
    """The Kenney character (``path``, a converted .snw) playing its clip on a floor under a
    low sun: its shadow is cast from the GPU-skinned stream."""
    from sinewy.anim import spawn_asset

    def configure(app: App) -> None:
        app.resource(RenderSettings).shadows = shadows

    app.add_system(configure, Stage.STARTUP)
    spawn_camera(app, Camera3D(fov_y=FOV_Y, clear_color=(0.3, 0.36, 0.45, 1)),
                 position=(3.2, 3.4, 5.2), target=(-0.6, 1.2, -0.6))
    spawn_light(app, SunLight(3.0), position=(0, 0, 0), target=(-0.7, -0.6, -0.6))
    GameObject(app, Model.plane(30.0), PbrMaterial((0.35, 0.36, 0.32), roughness=0.9))
    spawn_asset(app, path, clip=0, time=0.3)
