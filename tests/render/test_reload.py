"""Hot reload of a game's textures and shaders under ``sinewy run --watch``: files changed
during a headless run show in the next frames (read back), a broken one keeps the old one and
says so once."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from sinewy.core import cli, watch
from sinewy.core.cli import main

pytestmark = pytest.mark.gl

GAME = '''
import io, os
from pathlib import Path
import numpy as np
from PIL import Image
from sinewy.core.app import Stage
from sinewy.render.camera import Camera2D
from sinewy.render.material import Texture
from sinewy.render.shader import Shader
from sinewy.render.sprites import Sprite, SpriteSheet

HERE = Path(__file__).parent
TINT = HERE.joinpath("tint.frag").read_text()


def replace(name, data, step):
    """Write ``name`` as an editor does: a new file moved over the old one, a new time."""
    part = HERE / (name + ".part")
    part.write_bytes(data)
    os.utime(part, ns=(step * 10**9, step * 10**9))
    os.replace(part, HERE / name)


def png(colour):
    out = io.BytesIO()
    Image.fromarray(np.full((2, 2, 4), (*colour, 255), np.uint8)).save(out, "PNG")
    return out.getvalue()


def setup(app):
    app.spawn(Camera2D(clear_color=(0, 0, 0, 1)))
    shader = Shader("sprite.vert", "tint.frag")
    sheet = SpriteSheet(Texture.from_file("ship.png", filter="nearest"))
    app.spawn(Sprite(sheet, position=(8, 8), scale=16, shader=shader))

    def edit(app):
        from sinewy.render.system import Renderer
        frame = app.time.frame
        if frame in (2, 6, 9, 12):
            print("centre", *app.resource(Renderer).read()[8, 8])
        if frame == 3:
            replace("ship.png", png((10, 200, 60)), 3)
        if frame == 6:
            replace("tint.frag", TINT.replace("vec4(0.0, 1.0", "vec4(1.0, 0.0").encode(), 6)
        if frame == 9:
            replace("tint.frag", TINT.replace("color =", "colour =").encode(), 9)
            replace("ship.png", b"not a png", 9)

    app.add_system(edit, Stage.RENDER)
'''

TINT = """#version 430
in vec2 v_uv;
in vec4 v_color;
uniform sampler2D u_texture;
out vec4 color;
void main() { color = texture(u_texture, v_uv) * vec4(0.0, 1.0, 1.0, 1.0); }
"""


def test_textures_and_shaders_reload_and_a_broken_one_is_kept(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "game.py").write_text(GAME)
    (tmp_path / "tint.frag").write_text(TINT)
    Image.fromarray(np.full((2, 2, 4), (200, 100, 50, 255), np.uint8)).save(tmp_path / "ship.png")
    monkeypatch.setattr(cli, "Watcher", functools.partial(watch.Watcher, interval=0.0))
    code = main(["run", str(tmp_path), "--headless", "--frames", "14", "--size", "16x16",
                 "--watch"])
    out, err = capsys.readouterr()
    assert code == 0, err
    # the image times the tint, the tint (0, 1, 1) and then (1, 0, 1): a reference by hand
    seen = [tuple(map(int, line.split()[1:])) for line in out.splitlines()]
    assert seen == [(0, 100, 50), (0, 200, 60), (10, 0, 60), (10, 0, 60)]
    assert err.count("not reloaded, kept the previous one") == 2, err
    assert err.count("tint.frag: not reloaded") == 1 and err.count("ship.png: not reloaded") == 1
    assert "ship.png: not reloaded, kept the previous one: not a readable image" in err
    assert "tint.frag:6: " in err  # the compile error names the line
