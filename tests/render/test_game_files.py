"""What a new user meets: shaders and textures named relative to the game's folder (after the
shipped shaders), errors that list every place looked in, and a frame with no camera."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from sinewy.core.cli import main
from sinewy.render.material import Texture, TextureError
from sinewy.render.shader import SHADER_DIR, Shader, ShaderError

pytestmark = pytest.mark.gl

GAME = '''
import numpy as np
from sinewy.core.app import Stage
from sinewy.render.camera import Camera2D
from sinewy.render.material import Texture
from sinewy.render.shader import Shader
from sinewy.render.sprites import Sprite, SpriteSheet


def setup(app):
    app.spawn(Camera2D(clear_color=(0, 0, 0, 1)))
    shader = Shader("sprite.vert", "shaders/tint.frag")  # shipped, then the game's own
    sheet = SpriteSheet(Texture.from_file("art/ship.png", filter="nearest"))
    app.spawn(Sprite(sheet, position=(8, 8), scale=16, shader=shader))

    def look(app):
        from sinewy.render.system import Renderer
        frame = app.resource(Renderer).read()
        print("centre", *frame[8, 8])

    app.add_system(look, Stage.SHUTDOWN)
'''

TINT = """#version 430
in vec2 v_uv;
in vec4 v_color;
uniform sampler2D u_texture;
out vec4 color;
void main() { color = texture(u_texture, v_uv) * vec4(0.0, 1.0, 1.0, 1.0); }
"""


def test_a_game_finds_its_shaders_and_textures_in_its_own_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    game = tmp_path / "invaders"
    (game / "shaders").mkdir(parents=True)
    (game / "art").mkdir()
    (game / "game.py").write_text(GAME)
    (game / "shaders" / "tint.frag").write_text(TINT)
    Image.fromarray(np.full((2, 2, 4), (200, 100, 50, 255), np.uint8)).save(game / "art/ship.png")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # the game is run from another folder
    code = main(["run", str(game), "--headless", "--frames", "2", "--size", "16x16"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert out.split() == ["centre", "0", "100", "50"]  # the game's image, through its shader


def test_missing_game_files_list_every_place_looked_in(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ShaderError) as caught:
        Shader("sprite.vert", "glow.frag")
    shipped = Path(str(SHADER_DIR))
    assert str(caught.value) == (
        f"shader 'glow.frag' not found; looked for {shipped / 'glow.frag'}, "
        f"{tmp_path / 'glow.frag'}"
    )
    with pytest.raises(TextureError, match=rf"image 'ship.png' not found; looked for "
                                           rf"{tmp_path / 'ship.png'}$"):
        Texture.from_file("ship.png")


def test_a_frame_with_no_camera_warns_once() -> None:
    from sinewy.core.app import App
    from sinewy.render.plugin import RenderPlugin
    from sinewy.render.system import NO_CAMERA

    app = App([RenderPlugin(8, 8)], headless=True)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        app.run(frames=5)
    said = [w for w in caught if issubclass(w.category, RuntimeWarning)]
    assert [str(w.message) for w in said] == [NO_CAMERA]
    assert "no camera" in NO_CAMERA and "spawn_camera" in NO_CAMERA
