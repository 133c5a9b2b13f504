"""PBR shading: the rendered material grid and normal map against an independent numpy
evaluation of glTF 2.0's metallic-roughness BRDF (specification Appendix B), golden images,
alpha modes, lights and output settings."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pbr_scenes as scenes
import pytest
import render_scenes
from brdf_reference import brdf, srgb_decode, srgb_encode
from render_scenes import SIZE
from sinewy.core.app import App, Stage
from sinewy.render.camera import Camera3D, spawn_camera
from sinewy.render.capture import Recorder
from sinewy.render.context import RenderContext, RenderContextError
from sinewy.render.graphics import DirectionalLight, GameObject
from sinewy.render.lights import Output, PointLight, Sky, SpotLight, SunLight, spawn_light
from sinewy.render.material import Texture
from sinewy.render.model import Model
from sinewy.render.pbr import PbrMaterial
from sinewy.render.plugin import RenderPlugin, RenderSettings

pytestmark = pytest.mark.gl

# The rendered 8-bit sRGB value of each sampled pixel is within this many levels (of 255) of
# the numpy evaluation (on llvmpipe it matches exactly; float32 shading may round a pixel the
# other way); a planted bug in the shader moves thousands of pixels by far more.
LEVELS = 1


def plane_points() -> tuple[np.ndarray, np.ndarray]:
    """(pixel rows, cols) grid and the world point on z = 0 under each pixel's centre."""
    width, height = SIZE
    rows, cols = np.mgrid[0:height, 0:width]
    tan = np.tan(scenes.FOV_Y / 2)
    x_ndc = (cols + 0.5) / width * 2 - 1
    y_ndc = 1 - (rows + 0.5) / height * 2
    eye = np.array(scenes.EYE)
    direction = np.stack([x_ndc * tan * width / height, y_ndc * tan,
                          -np.ones_like(x_ndc)], axis=-1)
    points = eye + direction * (eye[2] / 1.0)  # the ray eye + t d meets z = 0 at t = eye.z
    return np.stack([rows, cols], axis=-1), points


def shade(points: np.ndarray, n: np.ndarray, base, metallic, roughness) -> np.ndarray:
    """The expected 8-bit sRGB colour at world ``points`` with normals ``n``: the point light
    (candela / d^2) plus the sun (lux), no sky, no tone mapping, exposure 1."""
    v = np.array(scenes.EYE) - points
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    to_light = np.array(scenes.LIGHT) - points
    d2 = np.sum(to_light ** 2, axis=-1, keepdims=True)
    f, n_l = brdf(n, to_light / np.sqrt(d2), v, base, metallic, roughness)
    color = f * n_l * scenes.LIGHT_CANDELA / d2
    sun = -np.array(scenes.SUN_DIRECTION) / np.linalg.norm(scenes.SUN_DIRECTION)
    f, n_l = brdf(n, np.broadcast_to(sun, points.shape), v, base, metallic, roughness)
    color += f * n_l * scenes.SUN_LUX
    return np.round(srgb_encode(color) * 255)


def test_material_grid_matches_the_numpy_brdf(gl) -> None:
    frame = render_scenes.render_scene(scenes.material_grid).astype(np.float64)
    pixels, points = plane_points()
    base = srgb_decode(np.array(scenes.BASE_SRGB) / 255.0)
    checked = 0
    for column in range(scenes.GRID):
        for row in range(scenes.GRID):
            cx, cy = scenes.tile_centre(column, row)
            inside = ((np.abs(points[..., 0] - cx) < 0.45 * scenes.TILE)
                      & (np.abs(points[..., 1] - cy) < 0.45 * scenes.TILE))
            metallic, roughness = scenes.grid_values(column, row)
            n = np.broadcast_to([0.0, 0.0, 1.0], points[inside].shape)
            expected = shade(points[inside], n, base, metallic, roughness)
            rendered = frame[pixels[inside][:, 0], pixels[inside][:, 1]]
            error = np.abs(rendered - expected).max()
            assert error <= LEVELS, (
                f"tile metallic {metallic:.2f} roughness {roughness:.2f}: a pixel is {error:.0f} "
                f"levels off the numpy BRDF (tolerance {LEVELS})")
            checked += int(inside.sum())
    assert checked > 5000  # the tiles cover many pixels: the check is not vacuous


def test_normal_map_matches_the_numpy_brdf(gl) -> None:
    """The derivative tangent frame of a quad with u along +x and v along +y: a texel's
    normal (x, y, z) is x along +x, y along +y, z along the face normal."""
    frame = render_scenes.render_scene(scenes.normal_mapped).astype(np.float64)
    pixels, points = plane_points()
    u, v = (points[..., 0] + 2) / 4, (points[..., 1] + 2) / 4
    texels = u * 64
    edge = np.abs(texels / 8 - np.round(texels / 8)) * 8  # texels from a slope boundary
    inside = (u > 0.02) & (u < 0.98) & (v > 0.02) & (v < 0.98) & (edge > 0.3)
    map_pixels = scenes.bumps()
    texel = map_pixels[0, np.clip(texels[inside].astype(int), 0, 63), :3] / 255.0 * 2 - 1
    n = texel / np.linalg.norm(texel, axis=-1, keepdims=True)
    expected = shade(points[inside], n, np.full(3, 0.6), 0.0, 0.6)
    rendered = frame[pixels[inside][:, 0], pixels[inside][:, 1]]
    error = np.abs(rendered - expected).max(axis=1)
    assert inside.sum() > 5000
    assert np.quantile(error, 0.999) <= LEVELS, f"normal map: {np.quantile(error, 0.999)} levels"


@pytest.mark.parametrize("name", ["material_grid", "spheres", "normal_mapped", "alpha",
                                  "shadowed"])
def test_pbr_scene_matches_golden(name: str, golden, gl) -> None:
    golden(render_scenes.render_scene(getattr(scenes, name)), f"pbr_{name}")


def one_quad(material: PbrMaterial, *, rotation=(0.0, 0.0, 0.0, 1.0), light=None, sky=0.0,
             settings=None):
    """The centre pixel of a frame with one quad facing the camera (lit by ``light``)."""

    def setup(app: App) -> None:
        if light is None:
            scenes.lit_setup(app, sky=sky)
        else:
            app.insert_resource(Sky(intensity=sky))
            spawn_camera(app, Camera3D(fov_y=scenes.FOV_Y, clear_color=(0, 0, 0, 1)),
                         position=scenes.EYE, target=(0, 0, 0))
            light(app)
        if settings is not None:
            app.add_system(settings, Stage.STARTUP)
        GameObject(app, scenes.quad(3.0), material, rotation=rotation)

    return render_scenes.render_scene(setup)[SIZE[1] // 2, SIZE[0] // 2].astype(int)


def test_back_faces_are_culled_unless_double_sided(gl) -> None:
    turned = (0.0, 1.0, 0.0, 0.0)  # half a turn about y: the back face looks at the camera
    assert one_quad(PbrMaterial(), rotation=turned).max() == 0
    lit = one_quad(PbrMaterial(double_sided=True), rotation=turned)
    assert (one_quad(PbrMaterial()) == lit).all() and lit.min() > 20


def test_alpha_mask_drops_fragments_below_the_cutoff(gl) -> None:
    dim = Texture(np.array([[(255, 255, 255, 100)]], np.uint8))
    assert one_quad(PbrMaterial(base_color_texture=dim, alpha_mode="mask")).max() == 0
    shown = one_quad(PbrMaterial(base_color_texture=dim, alpha_mode="mask", alpha_cutoff=0.3))
    assert shown.min() > 20


def dark(app: App) -> None:
    """No light at all (without a light component the DirectionalLight resource lights)."""
    app.insert_resource(DirectionalLight(color=(0.0, 0.0, 0.0)))


def output(exposure: float = 1.0, tone_mapping: str = "none"):
    """A startup system setting the RenderSettings' exposure and tone mapping."""
    def set_output(app: App) -> None:
        app.resource(RenderSettings).exposure = exposure
        app.resource(RenderSettings).tone_mapping = tone_mapping

    return set_output


def test_emissive_and_exposure(gl) -> None:
    glow = one_quad(PbrMaterial((0, 0, 0), emissive=(0.5, 0.25, 0.0)), light=dark,
                    settings=output())
    assert np.abs(glow - np.round(srgb_encode(np.array([0.5, 0.25, 0.0])) * 255)).max() <= 1
    brighter = one_quad(PbrMaterial((0, 0, 0), emissive=(0.25, 0.125, 0.0)), light=dark,
                        settings=output(exposure=2.0))
    assert np.abs(brighter - glow).max() <= 1


def pbr_neutral(color: np.ndarray) -> np.ndarray:
    """Khronos PBR Neutral (written from the Khronos specification's listing)."""
    x = color.min()
    color = color - (x - 6.25 * x * x if x < 0.08 else 0.04)
    peak = color.max()
    start, d = 0.76, 0.24
    if peak < start:
        return color
    new_peak = 1 - d * d / (peak + d - start)
    color = color * new_peak / peak
    g = 1 - 1 / (0.15 * (peak - new_peak) + 1)
    return (1 - g) * color + g * new_peak


@pytest.mark.parametrize("emissive", [(0.05, 0.3, 0.6), (2.0, 1.0, 0.4)])
def test_neutral_tone_mapping(emissive, gl) -> None:
    shown = one_quad(PbrMaterial((0, 0, 0), emissive=emissive), light=dark,
                     settings=output(tone_mapping="neutral"))
    expected = np.round(srgb_encode(pbr_neutral(np.array(emissive))) * 255)
    assert np.abs(shown - expected).max() <= 1


def test_spot_light_lights_inside_its_cone_only(gl) -> None:
    def spot(angle: float):
        return lambda app: spawn_light(app, SpotLight(20.0, inner_angle=angle * 0.8,
                                                      outer_angle=angle),
                                       position=(2.0, 0.0, 2.0), target=(0.0, 0.0, 0.0))

    assert one_quad(PbrMaterial(), light=spot(0.6)).min() > 20
    aside = lambda app: spawn_light(app, SpotLight(20.0, outer_angle=0.2),  # noqa: E731
                                    position=(2.0, 0.0, 2.0), target=(4.0, 0.0, 0.0))
    assert one_quad(PbrMaterial(), light=aside).max() == 0


def test_point_light_range_fades_to_nothing(gl) -> None:
    near = lambda rng: lambda app: spawn_light(app, PointLight(5.0, range=rng),  # noqa: E731
                                               position=(0.0, 0.0, 2.0))
    assert one_quad(PbrMaterial(), light=near(0.0)).min() > 20
    assert one_quad(PbrMaterial(), light=near(1.9)).max() == 0


def test_bad_values_are_refused_with_their_field() -> None:
    with pytest.raises(ValueError, match="roughness"):
        PbrMaterial(roughness=1.5)
    with pytest.raises(ValueError, match="alpha_mode"):
        PbrMaterial(alpha_mode="glass")
    with pytest.raises(TypeError, match="normal_texture"):
        PbrMaterial(normal_texture="bumps.png")
    with pytest.raises(ValueError, match="illuminance"):
        SunLight(float("nan"))
    with pytest.raises(ValueError, match="angles"):
        SpotLight(inner_angle=0.5, outer_angle=0.4)
    with pytest.raises(ValueError, match="tone_mapping"):
        Output(tone_mapping="filmic")


def box_hit(origins: np.ndarray, directions: np.ndarray, lo: np.ndarray,
            hi: np.ndarray) -> np.ndarray:
    """Whether each ray origin + t direction (t > 0) passes through the box [lo, hi]."""
    with np.errstate(divide="ignore", invalid="ignore"):
        a, b = (lo - origins) / directions, (hi - origins) / directions
    near = np.nanmax(np.minimum(a, b), axis=-1)
    far = np.nanmin(np.maximum(a, b), axis=-1)
    return (far >= np.maximum(near, 0.0))


def ground_pixels() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The camera ray of every pixel (built from the eye, target and field of view), the ground
    point it meets, and whether it meets the ground before anything else could."""
    width, height = SIZE
    eye = np.array(scenes.SHADOW_EYE)
    forward = -eye / np.linalg.norm(eye)
    right = np.cross(forward, (0.0, 1.0, 0.0))
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    rows, cols = np.mgrid[0:height, 0:width]
    tan = np.tan(scenes.FOV_Y / 2)
    x = ((cols + 0.5) / width * 2 - 1) * tan * width / height
    y = (1 - (rows + 0.5) / height * 2) * tan
    rays = forward + x[..., None] * right + y[..., None] * up
    t = -eye[1] / np.minimum(rays[..., 1], -1e-9)
    points = eye + rays * t[..., None]
    return rays, points, (rays[..., 1] < 0) & (np.abs(points[..., [0, 2]]).max(axis=-1) < 5.5)


def shadow_frames(**options) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The shadowed scene rendered with ``options``, without shadows, and without the sun."""
    frames = [render_scenes.render_scene(lambda app, o=o: scenes.shadowed(app, **o))
              for o in (options, {"shadows": False}, {"sun": 0.0})]
    return tuple(frame.astype(int) for frame in frames)


def check_shadow(shadowed: np.ndarray, unshadowed: np.ndarray, sunless: np.ndarray) -> None:
    """The ground is lit exactly as without shadows outside the cube's shadow (no acne) and
    lit by the sky alone inside it, where the sun's rays through the cube meet the ground;
    pixels within ``margin`` of the shadow's edge (the PCF blur) are not judged."""
    rays, points, ground = ground_pixels()
    eye = np.array(scenes.SHADOW_EYE)
    centre, half, margin = np.array(scenes.BOX_CENTRE), scenes.BOX_SIZE / 2, 0.12
    seen = ground & ~box_hit(eye, rays, centre - half - 0.05, centre + half + 0.05)
    towards_sun = np.broadcast_to(-np.array(scenes.SHADOW_SUN), points.shape)
    core = seen & box_hit(points, towards_sun, centre - half + margin, centre + half - margin)
    lit = seen & ~box_hit(points, towards_sun, centre - half - margin, centre + half + margin)
    assert core.sum() > 300 and lit.sum() > 20000
    acne = np.abs(shadowed[lit] - unshadowed[lit]).max(axis=1)
    assert acne.max() <= 1, f"{(acne > 1).sum()} lit ground pixels are darkened (acne)"
    missing = np.abs(shadowed[core] - sunless[core]).max(axis=1)
    assert missing.max() <= 1, f"{(missing > 1).sum()} pixels of the shadow are lit"
    assert (unshadowed[core] - sunless[core]).min() > 30  # the sun does light the ground


def test_a_floating_cube_casts_its_shadow_where_geometry_puts_it(gl) -> None:
    check_shadow(*shadow_frames())


def test_shadow_bias_zero_shows_acne(gl) -> None:
    with pytest.raises(AssertionError, match="acne"):
        check_shadow(*shadow_frames(bias=0.0))


@pytest.fixture(scope="module")
def kenney(fbx_dir, tmp_path_factory) -> Path:
    """The Kenney character converted (its clip plays through GPU skinning)."""
    pytest.importorskip("sinewy.anim")
    from sinewy.fbx.convert import convert_file

    path = tmp_path_factory.mktemp("kenney") / "kenney.snw"
    convert_file(fbx_dir / "ufbx" / "maya_kenney_character_7700_binary.fbx", path)
    return path


def character_frame(path: Path, shadows: bool = True) -> np.ndarray:
    from sinewy.anim import AnimPlugin

    app = App([RenderPlugin(*SIZE, headless=True), AnimPlugin()], headless=True)
    scenes.character(app, path, shadows=shadows)
    recorder = Recorder()
    app.insert_resource(recorder)
    app.run(frames=2)
    return recorder.frames[-1]


def test_the_skinned_character_casts_its_shadow(kenney, golden, gl) -> None:
    """Golden image; and the floor is darker with shadows on than off, over a patch the size of
    the character's shadow (the depth pass draws the GPU-skinned stream)."""
    frame = character_frame(kenney)
    golden(frame, "pbr_character")
    darker = (frame.astype(int) - character_frame(kenney, shadows=False)).max(axis=2) < -15
    assert darker.sum() > 800, darker.sum()


def edge_frame(msaa: int, *, headless: bool = True) -> np.ndarray:
    """A white square turned 30 degrees on black, unlit (emissive), drawn with ``msaa``."""

    def setup(app: App) -> None:
        app.insert_resource(RenderSettings(*SIZE, headless=headless, msaa=msaa,
                                           tone_mapping="none", shadows=False))
        dark(app)
        spawn_camera(app, Camera3D(fov_y=scenes.FOV_Y, clear_color=(0, 0, 0, 1)),
                     position=scenes.EYE, target=(0, 0, 0))
        GameObject(app, scenes.quad(3.0), PbrMaterial((0, 0, 0), emissive=(1, 1, 1)),
                   rotation=(0.0, 0.0, np.sin(np.pi / 12), np.cos(np.pi / 12)))

    return render_scenes.render_scene(setup, headless=headless).astype(int)


def test_msaa_smooths_edges(gl) -> None:
    """Without MSAA every pixel is black or white; with 4 samples the edge pixels take the
    covered fraction (quarters), and the square's area is the same."""
    plain, smooth = edge_frame(0), edge_frame(4)
    assert set(np.unique(plain)) == {0, 255}
    partial = (smooth[..., 0] > 0) & (smooth[..., 0] < 255)
    assert partial.sum() > 150  # the edges, four of about 100 pixels
    assert abs(srgb_decode(smooth / 255).mean() - srgb_decode(plain / 255).mean()) < 0.002
    with pytest.raises(RenderContextError, match="msaa"):
        RenderContext.create(8, 8, headless=True, samples=3)


def test_msaa_in_a_window_smooths_edges(display) -> None:
    window = edge_frame(4, headless=False)
    partial = (window[..., 0] > 0) & (window[..., 0] < 255)
    assert partial.sum() > 150, partial.sum()


def aces(color: np.ndarray) -> np.ndarray:
    """Stephen Hill's ACES fit (the glTF-Sample-Viewer's), written from its listing."""
    to_rrt = np.array([[0.59719, 0.35458, 0.04823], [0.07600, 0.90834, 0.01566],
                       [0.02840, 0.13383, 0.83777]])
    from_odt = np.array([[1.60475, -0.53108, -0.07367], [-0.10208, 1.10813, -0.00605],
                         [-0.00327, -0.07276, 1.07602]])
    v = to_rrt @ color
    v = (v * (v + 0.0245786) - 0.000090537) / (v * (0.983729 * v + 0.4329510) + 0.238081)
    return from_odt @ v


def test_aces_tone_mapping(gl) -> None:
    emissive = np.array([1.5, 0.6, 0.1])
    shown = one_quad(PbrMaterial((0, 0, 0), emissive=tuple(emissive)), light=dark,
                     settings=output(tone_mapping="aces"))
    assert np.abs(shown - np.round(srgb_encode(aces(emissive)) * 255)).max() <= 1


def test_fog_blends_towards_its_colour_with_distance(gl) -> None:
    fog, density = np.array([0.2, 0.3, 0.5]), 0.15

    def foggy(app: App) -> None:
        output()(app)
        app.resource(RenderSettings).fog_density = density
        app.resource(RenderSettings).fog_color = tuple(fog)

    shown = one_quad(PbrMaterial((0, 0, 0), emissive=(1.0, 0.5, 0.0)), light=dark,
                     settings=foggy)
    distance = scenes.EYE[2]  # the centre pixel looks straight at the quad
    expected = fog + (np.array([1.0, 0.5, 0.0]) - fog) * np.exp(-density * distance)
    assert np.abs(shown - np.round(srgb_encode(expected) * 255)).max() <= 1


def png(color) -> np.ndarray:
    import io

    from PIL import Image

    out = io.BytesIO()
    Image.new("RGBA", (2, 2), color).save(out, format="PNG")
    return np.frombuffer(out.getvalue(), np.uint8)


def test_an_assets_materials_become_pbr_materials(tmp_path: Path) -> None:
    """Each texture slot takes its image (decoded once, shared), alpha modes map, and a bad
    value names the file and material."""
    import dataclasses

    from sinewy.core.assets import Asset, ImageData, MaterialData
    from sinewy.core.assets.model import ALPHA_MASK
    from sinewy.render.assets import LoadedAsset

    images = [ImageData(f"i{k}.png", png((40 * k, 0, 0, 255)), 2, 2) for k in range(3)]
    base = MaterialData("metal", np.array([0.5, 0.4, 0.3, 1.0], np.float32),
                        np.array([0.0, 0.1, 0.0], np.float32), 0.9, 0.2,
                        base_color_texture=0, metallic_roughness_texture=1, normal_texture=2,
                        normal_scale=0.5, occlusion_texture=1, emissive_texture=-1,
                        alpha_mode=ALPHA_MASK, alpha_cutoff=0.25, double_sided=True)
    asset = Asset(None, materials=[base], images=images)  # no nodes: only materials are read
    (material,) = LoadedAsset(tmp_path / "a.snw", asset, []).materials()
    assert material.base_color == pytest.approx((0.5, 0.4, 0.3, 1.0))
    assert (material.metallic, material.roughness) == pytest.approx((0.9, 0.2))
    assert material.emissive == pytest.approx((0.0, 0.1, 0.0))
    assert material.metallic_roughness_texture is material.occlusion_texture  # decoded once
    assert material.base_color_texture.pixels[0, 0, 0] == 0
    assert material.normal_texture.pixels[0, 0, 0] == 80 and material.emissive_texture is None
    assert (material.alpha_mode, material.alpha_cutoff, material.double_sided,
            material.normal_scale) == ("mask", 0.25, True, 0.5)
    broken = dataclasses.replace(base, base_color=np.array([np.nan, 0, 0, 1], np.float32))
    asset.materials = [broken]
    with pytest.raises(ValueError, match=r"a.snw: material 0 'metal': PbrMaterial base_color"):
        LoadedAsset(tmp_path / "a.snw", asset, []).materials()


def test_a_shadowed_spot_light_casts_the_cube_shadow_below_it(gl) -> None:
    """A spot straight above the floating cube: with shadows the floor under the cube (where
    the light's rays through the cube land, a disc about the cube's size) is unlit."""

    def spot(shadows: bool):
        def setup(app: App) -> None:
            app.insert_resource(Sky(intensity=0.0))
            spawn_camera(app, Camera3D(fov_y=scenes.FOV_Y, clear_color=(0, 0, 0, 1)),
                         position=scenes.SHADOW_EYE, target=(0, 0, 0))
            spawn_light(app, SpotLight(60.0, outer_angle=0.7, shadows=shadows),
                        position=(0.0, 5.0, 0.0), target=(0.0, 0.0, 0.0))
            GameObject(app, Model.plane(12.0), PbrMaterial((0.6, 0.6, 0.55)))
            GameObject(app, Model.cube(scenes.BOX_SIZE), PbrMaterial((0.8, 0.3, 0.2)),
                       position=scenes.BOX_CENTRE)

        return render_scenes.render_scene(setup).astype(int)

    lit, shadowed = spot(False), spot(True)
    rays, points, ground = ground_pixels()
    eye = np.array(scenes.SHADOW_EYE)
    centre, half = np.array(scenes.BOX_CENTRE), scenes.BOX_SIZE / 2
    seen = ground & ~box_hit(eye, rays, centre - half - 0.05, centre + half + 0.05)
    to_spot = np.array([0.0, 5.0, 0.0]) - points
    under = seen & box_hit(points, to_spot, centre - half + 0.1, centre + half - 0.1)
    apart = seen & ~box_hit(points, to_spot, centre - half - 0.1, centre + half + 0.1) & (
        np.linalg.norm(points[..., [0, 2]], axis=-1) < 2.5)
    assert under.sum() > 100 and apart.sum() > 1000
    assert shadowed[under].max() == 0 and lit[under].min() > 30
    assert np.abs(shadowed[apart] - lit[apart]).max() <= 1


def test_uv_transforms_move_each_texture(gl) -> None:
    """A base colour texture red on its left half, green on its right: offset by half in u
    (KHR_texture_transform's matrix), the quad's left half shows green."""
    halves = np.zeros((1, 2, 4), np.uint8)
    halves[0, 0], halves[0, 1] = (255, 0, 0, 255), (0, 255, 0, 255)
    texture = Texture(halves, filter="nearest")
    shifted = np.tile(np.eye(3, dtype=np.float32)[:2], (5, 1, 1))
    shifted[0, 0, 2] = 0.5  # u' = u + 0.5 for the base colour only

    def left(material: PbrMaterial) -> np.ndarray:
        frame = render_scenes.render_scene(lambda app: (
            dark(app), spawn_camera(app, Camera3D(fov_y=scenes.FOV_Y), position=scenes.EYE,
                                    target=(0, 0, 0)),
            GameObject(app, scenes.quad(3.0), material)))
        return frame[SIZE[1] // 2, SIZE[0] // 2 - 30].astype(int)

    plain = left(PbrMaterial((0, 0, 0), emissive=(1, 1, 1), emissive_texture=texture))
    moved = left(PbrMaterial((0, 0, 0), emissive=(1, 1, 1), emissive_texture=texture,
                             uv_transforms=np.roll(shifted, 4, axis=0)))  # slot 4: emissive
    assert plain[0] > 200 and plain[1] < 50, plain
    assert moved[1] > 200 and moved[0] < 50, moved
    with pytest.raises(ValueError, match="uv_transforms"):
        PbrMaterial(uv_transforms=np.eye(3))
