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
    with pytest.raises(ShaderError, match=r"nothere\.vert: cannot read"):
        Shader(tmp_path / "nothere.vert", "sprite.frag")
