"""Materials and textures of spawned assets on screen: the textured cubes of the shared FBX files
(a texture file beside the FBX, and one embedded in it) against golden images, and each drawn
face's colour against the texture's pixel under the light, computed here with numpy from the
image file, the mesh and the camera; a missing texture falls back to the base colour; instances
share one material and one GPU texture."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import esper
import numpy as np
import pytest
from brdf_reference import brdf, srgb_decode, srgb_encode
from PIL import Image
from render_scenes import assert_golden, assert_similar
from sinewy.anim import AnimPlugin, spawn_asset
from sinewy.core.app import App
from sinewy.core.assets import Clip, load_asset, write_asset
from sinewy.core.assets.layout import TRACK_RECORD
from sinewy.fbx.convert import convert_file
from sinewy.render import Camera3D, Renderer, RenderPlugin, RenderSettings, Sky, spawn_camera
from sinewy.render.submesh import Submesh

pytestmark = pytest.mark.gl

SIZE = (320, 240)
EYE = np.array([2.4, 1.9, 3.1])
TARGET = np.array([0.0, 0.0, 0.0])
FOV_Y, NEAR, FAR = np.pi / 3, 0.1, 100.0
CASES = {"textures": "blender_293_textures_7400_binary.fbx",
         "embedded": "blender_293_embedded_textures_7400_binary.fbx"}


@pytest.fixture(scope="module")
def cubes(fbx_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The converted cubes, and ``missing``: the first FBX copied away from its textures."""
    folder = tmp_path_factory.mktemp("materials")
    out = {}
    for key, name in CASES.items():
        out[key] = folder / f"{key}.snw"
        convert_file(fbx_dir / "ufbx" / name, out[key])
    alone = tmp_path_factory.mktemp("alone") / CASES["textures"]
    shutil.copy(fbx_dir / "ufbx" / CASES["textures"], alone)
    out["missing"] = folder / "missing.snw"
    convert_file(alone, out["missing"])
    warnings = load_asset(out["missing"]).metadata["warnings"]
    assert any("checkerboard_diffuse.png" in w and "not found" in w for w in warnings)
    return out


def scene(skinning: str = "gpu") -> App:
    """The camera, lit by the DirectionalLight resource alone (no sky, no tone mapping)."""
    app = App([RenderPlugin(*SIZE, headless=True), AnimPlugin(skinning=skinning)],
              headless=True)
    app.insert_resource(RenderSettings(*SIZE, headless=True, tone_mapping="none"))
    app.insert_resource(Sky(intensity=0.0))
    spawn_camera(app, Camera3D(clear_color=(0.08, 0.1, 0.16, 1.0), fov_y=FOV_Y, near=NEAR,
                               far=FAR), position=tuple(EYE), target=tuple(TARGET))
    return app


def render(path: Path, count: int = 1) -> tuple[np.ndarray, App, list]:
    app = scene()
    cubes = [spawn_asset(app, path, position=(3.0 * k, 0.0, 0.0)) for k in range(count)]
    app.update()
    app.update()
    return app.resource(Renderer).read(), app, cubes


@pytest.mark.parametrize("case", sorted(CASES))
def test_textured_cube_matches_golden(cubes, case: str) -> None:
    frame, app, _ = render(cubes[case])
    app.shutdown()
    assert_golden(frame, f"asset_cube_{case}")


def test_embedded_and_beside_the_file_look_the_same(cubes) -> None:
    frames = []
    for case in sorted(CASES):
        frame, app, _ = render(cubes[case])
        app.shutdown()
        frames.append(frame)
    assert_similar(frames[0], frames[1], "embedded vs file texture")


# the independent computation --------------------------------------------------------------

def view_projection(aspect: float) -> np.ndarray:
    """OpenGL's look-at and perspective matrices, written out."""
    forward = (TARGET - EYE) / np.linalg.norm(TARGET - EYE)
    side = np.cross(forward, [0.0, 1.0, 0.0])
    side /= np.linalg.norm(side)
    up = np.cross(side, forward)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = side, up, -forward
    view[:3, 3] = -view[:3, :3] @ EYE
    f = 1.0 / np.tan(FOV_Y / 2)
    projection = np.array([[f / aspect, 0, 0, 0], [0, f, 0, 0],
                           [0, 0, (FAR + NEAR) / (NEAR - FAR), 2 * FAR * NEAR / (NEAR - FAR)],
                           [0, 0, -1, 0]])
    return projection @ view


def expected_face_colours(frame: np.ndarray, app: App, cube, texture: np.ndarray | None,
                          base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rendered and expected colours (0..255) at sample points inside every visible face: glTF's
    BRDF of the texel at the point's uv (sRGB-decoded; or ``base``) times the base colour
    factor, lit by the DirectionalLight resource as a sun of pi x its colour (lux), for the point
    projected to its pixel."""
    light = app.resource(Renderer).light
    to_light = -np.asarray(light.direction, np.float64)
    to_light /= np.linalg.norm(to_light)
    asset = cube.loaded.asset
    mesh = asset.meshes[0]
    material = asset.materials[0]
    place = cube.node_world(asset.nodes.names[mesh.node]) @ mesh.geometry_to_node
    world = mesh.positions @ place[:3, :3].T + place[:3, 3]
    normals = mesh.normals @ np.linalg.inv(place[:3, :3])
    vp = view_projection(SIZE[0] / SIZE[1])
    factor = np.asarray(material.base_color[:3], np.float64)
    got, want = [], []
    grid = [(a, b) for a in np.linspace(0.1, 0.8, 8) for b in np.linspace(0.1, 0.8, 8)
            if a + b <= 0.9]
    for triangle in np.asarray(mesh.indices, np.int64).reshape(-1, 3):
        corners, uvs = world[triangle], mesh.uvs[triangle]
        normal = normals[triangle[0]] / np.linalg.norm(normals[triangle[0]])
        for a, b in grid:
            weights = np.array([1 - a - b, a, b])
            point, uv = weights @ corners, weights @ uvs
            if normal @ (EYE - point) <= 0:
                continue
            clip = vp @ np.r_[point, 1.0]
            x = (clip[0] / clip[3] + 1) / 2 * SIZE[0]
            y = (1 - clip[1] / clip[3]) / 2 * SIZE[1]  # frames are top row first
            column, row = int(x), int(y)
            if texture is None:
                colour = base * factor
            else:
                height, width = texture.shape[:2]
                tx, ty = int(uv[0] * width), int((1 - uv[1]) * height)
                window = texture[ty - 2:ty + 3, tx - 2:tx + 3].reshape(-1, texture.shape[2])
                if ty < 2 or tx < 2 or len(window) < 25 or np.ptp(window, axis=0).max() > 2:
                    continue  # near a square's edge the filtered texel is a mix
                colour = srgb_decode(texture[ty, tx, :3] / 255.0) * factor
            toward_eye = (EYE - point) / np.linalg.norm(EYE - point)
            f, n_l = brdf(normal, to_light, toward_eye, colour, material.metallic,
                          material.roughness)
            got.append(frame[row, column])
            want.append(srgb_encode(f * n_l * np.pi * np.asarray(light.color)) * 255)
    return np.array(got, np.float64), np.array(want)


def test_each_face_shows_the_textures_pixel_under_the_light(cubes, fbx_dir: Path) -> None:
    image = np.asarray(Image.open(fbx_dir / "ufbx" / "textures" / "checkerboard_diffuse.png")
                       .convert("RGB"))
    frame, app, (cube,) = render(cubes["textures"])
    got, want = expected_face_colours(frame, app, cube, image, np.zeros(3))
    app.shutdown()
    assert len(got) >= 60, len(got)  # three faces seen, many squares on each
    assert np.abs(got - want).max() <= 3.0, np.abs(got - want).max()
    assert np.ptp(want, axis=0).max() > 60  # light and dark squares both sampled


def test_a_missing_texture_shows_the_base_colour(cubes) -> None:
    frame, app, (cube,) = render(cubes["missing"])
    material = cube.loaded.asset.materials[0]
    assert material.base_color_texture == -1
    got, want = expected_face_colours(frame, app, cube, None, np.ones(3))
    app.shutdown()
    assert len(got) >= 60, len(got)
    assert np.abs(got - want).max() <= 3.0, np.abs(got - want).max()


def test_instances_share_one_material_and_one_gpu_texture(cubes) -> None:
    _, app, instances = render(cubes["embedded"], count=2)
    with app.use_world():
        materials = {id(sub.material) for _, sub in esper.get_component(Submesh)}
    (material,) = instances[0].loaded.materials()
    assert materials == {id(material)}
    texture = material.base_color_texture
    assert texture is not None and len(texture._gpu) == 1
    assert texture.size == (128, 128)
    app.shutdown()


@pytest.mark.parametrize("skinning", ["gpu", "cpu"])
def test_the_skinned_stream_draws_the_same_textured_cube(cubes, tmp_path: Path,
                                                         skinning: str) -> None:
    """With a clip (that moves nothing) the cube is an animated asset: its mesh is skinned into
    the stream each frame (uvs carried through) and drawn with the same material."""
    asset = load_asset(cubes["textures"])
    still = Clip("still", 1.0, 30.0, 30.0, 0.0, 31, np.zeros(0, TRACK_RECORD),
                 np.zeros(0, np.uint8), np.zeros(0, np.uint8))
    animated = tmp_path / "animated.snw"
    write_asset(animated, dataclasses.replace(asset, clips=[still]))
    static, app, _ = render(cubes["textures"])
    app.shutdown()
    app = scene(skinning)
    cube = spawn_asset(app, animated, clip="still")
    assert cube.animator is not None and cube.loaded.material(0, 0).base_color_texture is not None
    app.update()
    app.update()
    skinned = app.resource(Renderer).read()
    app.shutdown()
    assert_similar(skinned, static, f"{skinning}-skinned vs static textured cube")


def test_an_image_that_does_not_decode_warns_and_shows_the_base_colour(cubes,
                                                                        tmp_path: Path) -> None:
    asset = load_asset(cubes["textures"])
    image = asset.images[0]
    broken = np.frombuffer(b"\x89PNG\r\n\x1a\n" + b"\x00" * 64, np.uint8)
    path = tmp_path / "broken.snw"
    write_asset(path, dataclasses.replace(
        asset, images=[dataclasses.replace(image, data=broken)]))
    app = App([RenderPlugin(*SIZE, headless=True), AnimPlugin()], headless=True)
    with pytest.warns(UserWarning, match=r"broken.snw: image 0 'checkerboard_diffuse.png': not "
                                         r"a readable image .*; the material shows its base"):
        cube = spawn_asset(app, path)
    material = cube.loaded.material(0, 0)
    assert material.base_color_texture is None
    assert material.base_color[:3] == pytest.approx([0.8] * 3, abs=1e-6)
    app.shutdown()
