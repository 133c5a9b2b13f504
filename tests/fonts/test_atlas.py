"""Atlases: the built-in pixel font cell by cell against its bit rows, lookups and kerning,
and errors for glyphs that cannot make an atlas."""

from __future__ import annotations

import numpy as np
import pytest
from fontmaker import cell_alpha
from sinewy.fonts import Font, FontError, GlyphImage
from sinewy.fonts import pixelfont as pf


def test_default_font_has_every_printable_ascii_character_as_drawn() -> None:
    font = Font.default()
    assert [chr(c) for c in font.codes] == [chr(c) for c in range(32, 127)]
    assert (font.ascent, font.descent, font.line_height) == (7, 2, 10)
    assert font.cell == (5 + 2, 9 + 2)  # 1 pixel of border
    for char, drawing in pf.GLYPHS.items():
        rows = drawing.split()
        expected = np.zeros((11, 7), np.uint8)  # the glyph's top row is row 1 of the cell
        for r, row in enumerate(rows):
            for c, bit in enumerate(row):
                expected[1 + r, 1 + c] = 255 * (bit == "#")
        assert np.array_equal(cell_alpha(font, ord(char)), expected), char
    assert np.all(font.texture.pixels[..., :3] == 255)  # white, coverage in alpha
    assert np.all(font.advance == 6)
    assert font.ink[font.index(np.array([32]))[0]] == np.False_
    assert font.ink.sum() == 94


def test_default_font_is_made_once() -> None:
    assert Font.default() is Font.default()


def test_missing_characters_map_to_the_replacement() -> None:
    font = Font.default()
    codes = np.array([ord("A"), 0xE9, ord("?"), 0x1F600, 0], np.uint32)
    found = font.codes[font.index(codes)]
    assert [chr(c) for c in found] == ["A", "?", "?", "?", "?"]
    assert ord("A") in font and 0xE9 not in font and "A" not in font


def square(size: int) -> np.ndarray:
    return np.full((size, size), 255, np.uint8)


def test_cells_keep_every_glyph_at_its_bearings() -> None:
    glyphs = [GlyphImage(65, square(2), left=-1, top=5, advance=4),
              GlyphImage(66, square(3), left=2, top=1, advance=6),
              GlyphImage(32, np.zeros((0, 0), np.uint8), advance=3)]
    font = Font("bearings", glyphs, ascent=5, descent=2, line_height=8)
    # ink spans x -1..5 and y -2..5 around the pen: cells of 6+2 by 7+2, pen at (2, 3)
    assert font.cell == (8, 9) and font.origin == (2, 3)
    a = cell_alpha(font, 65)
    ys, xs = np.nonzero(a)
    # the cell's row r is y = height - 1 - r - origin_y above the baseline
    assert (xs.min() - 2, 9 - 1 - ys.max() - 3) == (-1, 3)  # left edge, bottom row's y
    b = cell_alpha(font, 66)
    ys, xs = np.nonzero(b)
    assert (xs.min() - 2, 9 - 1 - ys.max() - 3) == (2, -2)


def test_kerning_pairs_by_code_and_by_glyph_index() -> None:
    glyphs = [GlyphImage(c, square(2), advance=3) for c in (65, 86, 84)]
    font = Font("kerned", glyphs, ascent=2, descent=0, line_height=3,
                kerning={(65, 86): -1.5, (84, 65): 0.5, (65, 999): -3})  # 999: not in the font
    assert font.kerning == {(65, 86): -1.5, (84, 65): 0.5}
    index = font.index(np.array([65, 86, 84, 65, 65], np.uint32))
    assert font.pair_kerning(index[:-1], index[1:]).tolist() == [-1.5, 0, 0.5, 0]
    plain = Font("plain", glyphs, ascent=2, descent=0, line_height=3)
    assert plain.pair_kerning(index[:-1], index[1:]) is None


@pytest.mark.parametrize(("glyph", "message"), [
    (GlyphImage(65, np.zeros((2, 2), np.float32)), "character 65 has pixels of shape"),
    (GlyphImage(65, np.zeros((2, 2, 3), np.uint8)), r"has pixels of shape \(2, 2, 3\)"),
    (GlyphImage(10, square(1)), "character code 10 cannot be a glyph"),
    (GlyphImage(65, square(1), advance=float("nan")), "character 65 has advance nan"),
])
def test_bad_glyphs_are_refused_by_name(glyph: GlyphImage, message: str) -> None:
    with pytest.raises(FontError, match=f"^mine: .*{message}"):
        Font("mine", [glyph], ascent=1, descent=0, line_height=1)


def test_bad_fonts_are_refused() -> None:
    with pytest.raises(FontError, match="twice"):
        Font("dup", [GlyphImage(65, square(1)), GlyphImage(65, square(1))], ascent=1, descent=0,
             line_height=1)
    with pytest.raises(FontError, match="no glyphs"):
        Font("empty", [], ascent=1, descent=0, line_height=1)
    with pytest.raises(FontError, match="line_height -1"):
        Font("neg", [GlyphImage(65, square(1))], ascent=1, descent=0, line_height=-1)
    with pytest.raises(FontError, match="more than 16384 a side"):
        Font("huge", [GlyphImage(c, np.broadcast_to(np.uint8(255), (2000, 2000)))
                      for c in range(65, 165)], ascent=1,
             descent=0, line_height=1)
