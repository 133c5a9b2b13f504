"""Rendered text, headless: pixel for pixel against the font's bit rows, and golden images of
text over a 3D scene, of a TrueType font and of a BMFont.

Regenerate with ``SINEWY_REGEN_GOLDEN=1 .venv/bin/python -m pytest tests/fonts/test_golden.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import text_scenes as scenes
from fontmaker import text_fnt, write_pages
from sinewy.fonts import Font, Text
from sinewy.fonts import pixelfont as pf
from sinewy.render import Camera2D

pytestmark = pytest.mark.gl


def expected_frame(text: str, x0: int, baseline: int, scale: int, size: tuple[int, int]):
    """White text on black drawn from the pixel font's bit rows, by hand."""
    width, height = size
    frame = np.zeros((height, width, 3), np.uint8)
    for i, char in enumerate(text):
        for r, row in enumerate(pf.GLYPHS[char].split()):
            for c, bit in enumerate(row):
                if bit == "#":
                    left = x0 + scale * (pf.ADVANCE * i + c)
                    bottom = baseline + scale * (pf.ASCENT - 1 - r)  # pixels up from the bottom
                    frame[height - bottom - scale:height - bottom, left:left + scale] = 255
    return frame


@pytest.mark.parametrize("scale", [1, 3])
def test_pixel_font_lands_texel_for_pixel(headless, scale: int) -> None:
    message = "Hi! gq_|@"
    size = (200, 60)

    def setup(app):
        app.spawn(Camera2D(clear_color=(0, 0, 0, 1)))
        app.spawn(Text(message, position=(10.4, 20.2), scale=scale))  # snapped to (10, 20)

    frame = scenes.render(setup, size=size)
    expected = expected_frame(message, 10, 20, scale, size)
    assert np.array_equal(frame, expected), f"{(frame != expected).any(axis=2).sum()} pixels off"


def test_text_over_a_3d_scene(headless, golden) -> None:
    golden(scenes.render(scenes.hud_over_3d), "text_over_3d")


def test_a_missing_glyph_fails_the_golden_comparison(headless, golden) -> None:
    frame = scenes.render(lambda app: scenes.hud_over_3d(app, score="SCORE 0123"))
    with pytest.raises(AssertionError, match=r"text_over_3d: \d+ pixels off"):
        golden(frame, "text_over_3d", regenerate=False)


def test_truetype_text_with_kerning(headless, golden, tmp_path: Path) -> None:
    font = scenes.test_ttf(tmp_path)
    golden(scenes.render(lambda app: scenes.kerned_ttf(app, font)), "truetype_text")


def test_bmfont_text(headless, golden, tmp_path: Path) -> None:
    write_pages(tmp_path)
    (tmp_path / "test.fnt").write_text(text_fnt())
    font = Font.from_bmfont(tmp_path / "test.fnt")
    golden(scenes.render(lambda app: scenes.bitmap_font(app, font)), "bmfont_text")
