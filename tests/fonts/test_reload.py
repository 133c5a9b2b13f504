"""Hot reload of a font file in a watching App: the same Font takes the new atlas and metrics,
its texts are laid out again with them, and a broken file keeps the old font (one error)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from fontmaker import GLYPHS, PIXELS, make_font
from sinewy.core.app import Order, Stage
from sinewy.core.watch import Watcher, poll_watched
from sinewy.fonts import Font, Text, Texts
from sinewy.render import Camera2D
from text_scenes import text_app

pytestmark = pytest.mark.gl


def replace(path: Path, made: Path, step: int) -> None:
    """Move ``made`` over ``path`` as an editor saves, with a new time."""
    os.utime(made, ns=(step * 10**9, step * 10**9))
    os.replace(made, path)


def test_a_changed_font_lays_its_texts_out_again(tmp_path: Path, capsys) -> None:
    path = make_font(tmp_path / "arcade.ttf")
    app = text_app()
    app.insert_resource(Watcher(interval=0.0))
    app.add_system(poll_watched, Stage.INPUT, order=Order.FIRST)
    app.spawn(Camera2D())
    with app.use_world():
        font = Font.from_truetype(path, PIXELS)
    title = Text("AV", font, position=(10, 40))
    app.spawn(title)
    app.update()
    advance = GLYPHS["A"][1]  # pixels at PIXELS per em: one square per pixel
    assert title.size[0] == 2 * advance and font.kerning == {}
    a, v = (glyph.position[0] for glyph in title.glyphs)
    assert v - a == advance

    replace(path, make_font(tmp_path / "new.ttf", features="feature kern { pos A V -200; } kern;"),
            2)
    app.update()
    assert font.generation == 1 and font.kerning == {(ord("A"), ord("V")): -2.0}
    a, v = (glyph.position[0] for glyph in title.glyphs)
    assert v - a == advance - 2 and title.size[0] == 2 * advance - 2  # 200 units: 2 pixels
    assert list(app.resource(Texts).pools) == [id(font)]

    (tmp_path / "broken.ttf").write_bytes(b"not a font at all")
    replace(path, tmp_path / "broken.ttf", 3)
    for _ in range(3):
        app.update()
    assert font.generation == 1 and title.size[0] == 2 * advance - 2
    assert capsys.readouterr().err.count("arcade.ttf: not reloaded, kept the previous one") == 1
    app.shutdown()
