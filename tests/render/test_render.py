"""The render system: depth testing, the light, camera order and viewports, resize, uniforms."""

from __future__ import annotations

import numpy as np
import pytest
from sinewy.core.app import App, Order, Stage, Window
from sinewy.render.camera import Camera2D, Camera3D, spawn_camera
from sinewy.render.capture import Recorder
from sinewy.render.graphics import DirectionalLight, GameObject
from sinewy.render.material import Material, Texture
from sinewy.render.model import Model
from sinewy.render.plugin import RenderPlugin
from sinewy.render.shader import Shader, ShaderError
from sinewy.render.sprites import Sprite, SpriteSheet
from sinewy.render.system import Renderer

pytestmark = pytest.mark.gl


def _frames(app: App, frames: int = 1) -> list[np.ndarray]:
    recorder = Recorder()
    app.insert_resource(recorder)
    app.run(frames=frames)
    return recorder.frames


def _centre(frame: np.ndarray) -> tuple[int, ...]:
    return tuple(int(c) for c in frame[frame.shape[0] // 2, frame.shape[1] // 2])


def _unlit(app: App) -> None:
    app.insert_resource(DirectionalLight(color=(0, 0, 0), ambient=(1, 1, 1)))


@pytest.mark.parametrize("near_first", [True, False])
def test_depth_test_hides_the_far_cube_whatever_the_order(near_first: bool) -> None:
    app = App(plugins=[RenderPlugin(64, 64)], headless=True)
    _unlit(app)
    spawn_camera(app, Camera3D(), position=(0, 0, 5), target=(0, 0, 0))
    near = dict(material=Material(color=(1, 0, 0)), position=(0, 0, 1))
    far = dict(material=Material(color=(0, 1, 0)), position=(0, 0, -1), scale=3)
    for spec in (near, far) if near_first else (far, near):
        GameObject(app, Model.cube(), **spec)
    frame = _frames(app)[0]
    assert _centre(frame) == (255, 0, 0)
    assert tuple(frame[18, 32]) == (0, 255, 0)  # the big far cube shows around the near one


def test_directional_light_brightens_faces_towards_it() -> None:
    app = App(plugins=[RenderPlugin(64, 64)], headless=True)
    app.insert_resource(DirectionalLight(direction=(0, 0, -1), color=(0.8, 0.8, 0.8),
                                         ambient=(0.2, 0.2, 0.2)))
    spawn_camera(app, Camera3D(), position=(0, 0, 4), target=(0, 0, 0))
    GameObject(app, Model.cube(), Material(color=(1, 1, 1)))
    lit = _centre(_frames(app)[0])
    assert lit == (255, 255, 255)  # facing the light: ambient 0.2 + 0.8

    app = App(plugins=[RenderPlugin(64, 64)], headless=True)
    app.insert_resource(DirectionalLight(direction=(0, 0, 1), color=(0.8, 0.8, 0.8),
                                         ambient=(0.2, 0.2, 0.2)))
    spawn_camera(app, Camera3D(), position=(0, 0, 4), target=(0, 0, 0))
    GameObject(app, Model.cube(), Material(color=(1, 1, 1)))
    assert _centre(_frames(app)[0]) == (51, 51, 51)  # facing away: ambient only


def test_hud_camera_draws_over_the_scene_and_keeps_it() -> None:
    app = App(plugins=[RenderPlugin(80, 60)], headless=True)
    _unlit(app)
    spawn_camera(app, Camera3D(clear_color=(0, 0, 1, 1)), position=(0, 0, 3), target=(0, 0, 0))
    GameObject(app, Model.cube(), Material(color=(1, 0, 0)))
    app.spawn(Camera2D(clear_color=None, order=1))
    app.spawn(Sprite(SpriteSheet(Texture.solid()), position=(5, 5), scale=10))
    frame = _frames(app)[0]
    assert _centre(frame) == (255, 0, 0)  # the 3D scene survives the HUD pass
    assert tuple(frame[-3, 3]) == (255, 255, 255)  # HUD sprite at the bottom-left
    assert tuple(frame[2, -3]) == (0, 0, 255)


def test_viewports_and_resize() -> None:
    app = App(plugins=[RenderPlugin(100, 50)], headless=True)
    app.spawn(Camera2D(viewport=(0, 0, 0.5, 1), clear_color=(1, 0, 0, 1)))
    app.spawn(Camera2D(viewport=(0.5, 0, 0.5, 1), clear_color=(0, 1, 0, 1)))
    app.spawn(Camera2D(viewport=(0.5, 0.5, 0.5, 0.5), clear_color=(0, 0, 1, 1), order=1))

    def resize(app: App) -> None:
        if app.time.frame == 1:
            app.resource(Renderer).context.resize(40, 20)

    app.add_system(resize, Stage.INPUT)
    sizes = []
    app.add_system(lambda app: sizes.append((app.resource(Window).width,
                                             app.resource(Window).height)), Stage.SHUTDOWN)
    first, second = _frames(app, 2)
    assert first.shape == (50, 100, 3) and second.shape == (20, 40, 3)
    for frame in (first, second):
        h, w = frame.shape[:2]
        assert tuple(frame[h - 1, 0]) == (255, 0, 0)
        assert tuple(frame[h - 1, w - 1]) == (0, 255, 0)  # bottom-right quarter
        assert tuple(frame[0, w - 1]) == (0, 0, 255)  # top-right quarter, drawn later
    assert sizes == [(40, 20)]


def test_perspective_aspect_follows_the_viewport() -> None:
    app = App(plugins=[RenderPlugin(120, 60)], headless=True)
    _unlit(app)
    spawn_camera(app, Camera3D(clear_color=(0, 0, 0, 1)), position=(0, 0, 4), target=(0, 0, 0))
    GameObject(app, Model.plane(1.0), Material(color=(1, 1, 1)),
               rotation=(np.sin(np.pi / 4), 0, 0, np.cos(np.pi / 4)))  # face the camera
    frame = _frames(app)[0]
    rows, cols = np.nonzero(frame[..., 0] > 128)
    height, width = np.ptp(rows) + 1, np.ptp(cols) + 1
    assert abs(width - height) <= 1  # a square stays square in a 2:1 frame


def test_object_uniforms_and_their_errors(tmp_path) -> None:
    fragment = tmp_path / "tint.frag"
    fragment.write_text(
        "#version 430\nin vec3 v_normal;\nin vec2 v_uv;\nuniform vec3 u_tint;\n"
        "out vec4 f_color;\nvoid main() { f_color = vec4(u_tint, 1.0); }\n"
    )
    shader = Shader("mesh.vert", fragment)
    app = App(plugins=[RenderPlugin(32, 32)], headless=True)
    spawn_camera(app, Camera3D(), position=(0, 0, 3), target=(0, 0, 0))
    GameObject(app, Model.cube(), shader=shader, uniforms={"u_tint": (0.0, 1.0, 1.0)})
    assert _centre(_frames(app)[0]) == (0, 255, 255)

    app = App(plugins=[RenderPlugin(32, 32)], headless=True)
    spawn_camera(app, Camera3D(), position=(0, 0, 3), target=(0, 0, 0))
    GameObject(app, Model.cube(), shader=shader, uniforms={"u_missing": 1.0})
    with pytest.raises(ShaderError, match=r"'u_missing' is not an active uniform of .*tint\.frag"):
        app.run(frames=1)


def test_model_without_a_needed_attribute_is_named() -> None:
    app = App(plugins=[RenderPlugin(32, 32)], headless=True)
    spawn_camera(app, Camera3D(), position=(0, 0, 3), target=(0, 0, 0))
    GameObject(app, Model({"position": [(0, 0, 0), (1, 0, 0), (0, 1, 0)]}, name="bare"))
    with pytest.raises(ShaderError, match=r"model 'bare' has no attribute for shader inputs"):
        app.run(frames=1)


def test_bad_camera_settings() -> None:
    with pytest.raises(ValueError, match="viewport"):
        Camera3D(viewport=(0.5, 0, 0.8, 1))
    with pytest.raises(ValueError, match="near"):
        Camera3D(near=0)
    with pytest.raises(ValueError, match="height"):
        Camera2D(height=-1)


def test_textured_material() -> None:
    checker = np.zeros((2, 2, 4), np.uint8)
    checker[0, 0] = checker[1, 1] = (255, 255, 255, 255)
    checker[0, 1] = checker[1, 0] = (255, 0, 0, 255)
    app = App(plugins=[RenderPlugin(64, 64)], headless=True)
    _unlit(app)
    spawn_camera(app, Camera3D(fov_y=0.5), position=(0, 0, 4), target=(0, 0, 0))
    GameObject(app, Model.cube(), Material(texture=Texture(checker, filter="nearest")))
    frame = _frames(app)[0]
    # the front face (+Z) shows the image upright: white at top-left and bottom-right
    assert tuple(frame[20, 20]) == (255, 255, 255) and tuple(frame[20, 44]) == (255, 0, 0)
    assert tuple(frame[44, 20]) == (255, 0, 0) and tuple(frame[44, 44]) == (255, 255, 255)


def test_replacing_the_light_resource_takes_effect() -> None:
    app = App(plugins=[RenderPlugin(32, 32)], headless=True)
    spawn_camera(app, Camera3D(), position=(0, 0, 3), target=(0, 0, 0))
    GameObject(app, Model.cube(), Material(color=(1, 1, 1)))

    def darken(app: App) -> None:
        if app.time.frame == 1:
            app.insert_resource(DirectionalLight(color=(0, 0, 0), ambient=(0.5, 0, 0)))

    app.add_system(darken, Stage.UPDATE)
    first, second = _frames(app, 2)
    assert _centre(first)[1] > 0 and _centre(second) == (128, 0, 0)


def test_apps_in_a_loop_release_every_gl_object_even_of_despawned_objects() -> None:
    # models, shaders and textures are shared by the Apps; each App must free what it made of
    # them, also for objects and sprites removed before shutdown
    model, texture = Model.cube(), Texture.solid((0, 255, 0, 255))
    shader = Shader("mesh.vert", "mesh.frag")
    sprite_shader = Shader("sprite.vert", "sprite.frag")
    for _ in range(12):
        app = App(plugins=[RenderPlugin(32, 32)], headless=True)
        spawn_camera(app, Camera3D(), position=(0, 0, 4))
        app.spawn(Camera2D(clear_color=None, order=1))
        cube = GameObject(app, model, Material(texture=texture), shader=shader)
        sprite = app.spawn(Sprite(SpriteSheet(texture), position=(4, 4), shader=sprite_shader))

        def remove(app: App, cube: GameObject = cube, sprite: int = sprite) -> None:
            if app.time.frame == 2:
                app.despawn(cube.entity)
                app.despawn(sprite)

        app.add_system(remove, Stage.ANIMATION)
        app.run(frames=4)
        assert not model._gpu and not texture._gpu
        assert not shader._programs and not sprite_shader._programs


def test_models_of_removed_objects_are_freed_while_the_app_runs() -> None:
    # a game that makes a new mesh now and then (terrain chunks, procedural shapes) must not
    # keep the GPU buffers of every mesh it ever drew until shutdown
    app = App(plugins=[RenderPlugin(32, 32)], headless=True)
    _unlit(app)
    spawn_camera(app, Camera3D(), position=(0, 0, 3), target=(0, 0, 0))
    models: list[Model] = []
    current: list[GameObject] = []

    def replace(app: App) -> None:
        if current:
            app.despawn(current.pop().entity)
        models.append(Model.cube(0.2 + 0.05 * len(models)))
        current.append(GameObject(app, models[-1], Material(color=(0, 1, 0))))

    uploaded: list[int] = []
    app.add_system(replace, Stage.UPDATE)
    app.build()  # added after the render plugin's draw, at the same label: runs after it
    app.add_system(lambda app: uploaded.append(sum(bool(m._gpu) for m in models)), Stage.RENDER,
                   order=Order.LAST)
    frames = _frames(app, 20)
    assert max(uploaded) == 1
    # what is drawn is the newest cube: it grows every frame
    widths = [int((frame[16, :, 1] > 0).sum()) for frame in frames]
    assert widths == sorted(widths) and widths[-1] > widths[1]


def test_graphics_object_parts_of_the_wrong_type_are_named() -> None:
    from sinewy.render.graphics import GraphicsObject

    with pytest.raises(TypeError, match=r"GraphicsObject.material = \(1, 0, 0\): expected a Mat"):
        GraphicsObject(Model.cube(), (1, 0, 0))
    with pytest.raises(TypeError, match=r"GraphicsObject.model = 'cube': expected a Model"):
        GraphicsObject("cube")
    app = App(plugins=[RenderPlugin(8, 8)], headless=True)
    with pytest.raises(TypeError, match=r"GraphicsObject.shader = 'mesh.vert': expected a Shader"):
        GameObject(app, Model.cube(), shader="mesh.vert")


def _front_face(material: Material, light: DirectionalLight) -> tuple[int, ...]:
    """The centre pixel of a cube's front face (+Z) seen straight on from +Z."""
    app = App(plugins=[RenderPlugin(64, 64)], headless=True)
    app.insert_resource(light)
    spawn_camera(app, Camera3D(), position=(0, 0, 4), target=(0, 0, 0))
    GameObject(app, Model.cube(), material)
    return _centre(_frames(app)[0])


def _highlight(roughness: float) -> float:
    """mesh.frag's highlight at its peak (normal, light and view aligned) per unit light."""
    gloss = 1 - roughness
    shininess = 2 ** (11 * gloss)
    return gloss * (shininess + 8) / 8


def test_emissive_adds_to_the_lit_colour() -> None:
    away = DirectionalLight(direction=(0, 0, 1), color=(0.8, 0.8, 0.8), ambient=(0.2, 0.2, 0.2))
    grey = Material(color=(0.5, 0.5, 0.5), emissive=(0.3, 0.0, 0.5))
    assert _front_face(grey, away) == (102, 26, 153)  # 0.1 ambient-lit + (0.3, 0, 0.5)


@pytest.mark.parametrize(("metallic", "roughness"), [(0.0, 1.0), (0.0, 0.5), (0.0, 0.2),
                                                     (1.0, 0.5), (1.0, 1.0), (0.5, 0.6)])
def test_metallic_and_roughness_at_the_highlight(metallic: float, roughness: float) -> None:
    """Facing the light and the camera: the diffuse part (its share 1 - metallic) plus the
    highlight, which reflects 0.04 of the light off a non-metal and the colour off a metal."""
    light = DirectionalLight(direction=(0, 0, -1), color=(0.2, 0.2, 0.2), ambient=(0.1, 0.1, 0.1))
    base = np.array([1.0, 0.5, 0.25])
    got = _front_face(Material(color=tuple(base), metallic=metallic, roughness=roughness), light)
    reflectance = 0.04 * (1 - metallic) + base * metallic
    want = base * (0.1 + 0.2 * (1 - metallic)) + reflectance * 0.2 * _highlight(roughness)
    # 1.5: the centre pixel is half a pixel off the exact peak (sharp at roughness 0.2)
    assert np.abs(np.array(got) - np.clip(want, 0, 1) * 255).max() <= 1.5, (got, want * 255)


def test_the_default_material_is_lambert() -> None:
    light = DirectionalLight(direction=(0, 0, -1), color=(0.5, 0.5, 0.5), ambient=(0.25, 0, 0))
    assert _front_face(Material(color=(1, 1, 1)), light) == (191, 128, 128)


def test_camera_eye_of_perspective_and_orthographic_views() -> None:
    from sinewy.core.math import affine_inverse, look_at
    from sinewy.render.graphics import camera_eye

    eye = np.array([1.5, 2.0, 4.0], np.float32)
    view = look_at(eye, np.zeros(3, np.float32), np.array([0, 1, 0], np.float32))
    got = camera_eye(Camera3D().view_projection(view, (0, 0, 64, 48)))
    np.testing.assert_allclose(got, (*eye, 1.0), atol=1e-4)
    ortho = Camera2D(height=10.0).view_projection(view, (0, 0, 64, 48))
    toward = affine_inverse(view)[:3, 2]  # the camera's +Z: from the scene towards it
    np.testing.assert_allclose(camera_eye(ortho), (*toward, 0.0), atol=1e-5)


@pytest.mark.parametrize(("field", "value", "message"), [
    ("metallic", 1.5, "Material metallic 1.5: expected 0..1"),
    ("roughness", float("nan"), "Material roughness nan: expected 0..1"),
    ("emissive", (1.0, -0.1, 0.0), "expected 3 finite components >= 0"),
    ("emissive", (1.0, 0.0), "expected 3 finite components >= 0"),
])
def test_material_surface_values_are_checked(field: str, value, message: str) -> None:
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        Material(**{field: value})
