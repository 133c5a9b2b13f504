"""Shaders: package data compiles; compile and link errors name the file and line."""

from __future__ import annotations

from pathlib import Path

import pytest
from sinewy.render.shader import Shader, ShaderError, mesh_shader, sprite_shader

pytestmark = pytest.mark.gl


def test_shipped_shaders_compile(gl) -> None:
    for shader in (mesh_shader(), sprite_shader()):
        program = shader.program(gl)
        assert "u_view_proj" in program
        assert shader.program(gl) is program  # compiled once per context


def test_compile_error_names_file_line_and_source(gl, tmp_path: Path) -> None:
    bad = tmp_path / "bad.frag"
    bad.write_text("#version 430\nout vec4 color;\nvoid main() {\n    color = vec3(1.0);\n}\n")
    with pytest.raises(ShaderError) as caught:
        Shader("sprite.vert", bad).program(gl)
    message = str(caught.value)
    assert f"{bad}:4:" in message
    assert "color = vec3(1.0);" in message
    assert "sinewy/render/shaders/sprite.vert" in message


def test_link_error_names_both_files(gl, tmp_path: Path) -> None:
    bad = tmp_path / "unmatched.frag"
    bad.write_text(
        "#version 430\nin vec3 v_missing;\nout vec4 c;\nvoid main() { c = vec4(v_missing, 1); }\n"
    )
    with pytest.raises(ShaderError, match="cannot link") as caught:
        Shader("sprite.vert", bad).program(gl)
    assert str(bad) in str(caught.value) and "v_missing" in str(caught.value)


def test_missing_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(ShaderError, match=r"shader .*nothere\.vert. not found; looked for"):
        Shader(tmp_path / "nothere.vert", "sprite.frag")


FLAT_VERT = """#version 430
in vec3 in_position;
uniform mat4 u_view_proj;
void main() { gl_Position = u_view_proj * vec4(in_position, 1.0); }
"""
FLAT_FRAG = "#version 430\nout vec4 color;\nvoid main() { color = vec4(1.0); }\n"


def test_a_custom_shader_without_the_renderers_inputs_is_named(tmp_path: Path) -> None:
    from sinewy.core.app import App
    from sinewy.render.camera import Camera2D, Camera3D, spawn_camera
    from sinewy.render.graphics import GameObject
    from sinewy.render.material import Texture
    from sinewy.render.model import Model
    from sinewy.render.plugin import RenderPlugin
    from sinewy.render.sprites import Sprite, SpriteSheet

    (tmp_path / "flat.vert").write_text(FLAT_VERT)
    (tmp_path / "flat.frag").write_text(FLAT_FRAG)
    shader = Shader(tmp_path / "flat.vert", tmp_path / "flat.frag")
    app = App(plugins=[RenderPlugin(16, 16)], headless=True)
    spawn_camera(app, Camera3D(), position=(0, 0, 5))
    GameObject(app, Model.cube(), shader=shader)
    with pytest.raises(ShaderError, match=r"flat\.vert .*mesh shader.*'u_base'.*mesh\.vert"):
        app.run(frames=1)
    app = App(plugins=[RenderPlugin(16, 16)], headless=True)
    app.spawn(Camera2D())
    app.spawn(Sprite(SpriteSheet(Texture.solid()), shader=shader))
    with pytest.raises(ShaderError, match=r"flat\.vert .*sprite shader.*'in_corner'.*sprite\.vert"):
        app.run(frames=1)
