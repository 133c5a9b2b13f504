"""Tiny TrueType fonts made in code with fontTools, for the tests: each glyph is bit rows whose
``#`` are squares of ``UNIT`` font units, so at ``PIXELS`` pixels per em every square is exactly
one pixel and the expected bitmap is known without any rasteriser."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from fontTools.feaLib.builder import addOpenTypeFeaturesFromString
from fontTools.fontBuilder import FontBuilder
from fontTools.pens.ttGlyphPen import TTGlyphPen
from fontTools.ttLib import newTable
from fontTools.ttLib.tables._k_e_r_n import KernTable_format_0
from sinewy.fonts import Font

UPEM = 1000
UNIT = 100  # font units per square
PIXELS = UPEM // UNIT  # the size at which a square is one pixel
ASCENT, DESCENT = 8, 2  # squares

# character -> (bit rows from the top, the row of the baseline's first row below, advance)
GLYPHS = {
    "A": ([".##.", "#..#", "####", "#..#", "#..#"], 5),
    "V": (["#..#", "#..#", "#..#", ".##.", ".##."], 5),
    "T": (["####", ".#..", ".#..", ".#..", ".#.."], 5),
    "o": (["....", ".##.", "#..#", "#..#", ".##."], 5),
    "g": ([".###", "#..#", ".###", "...#", "###."], 5),  # the last two rows below the baseline
    "H": (["#..#", "#..#", "####", "#..#", "#..#"], 5),
    "?": (["###.", "...#", ".##.", "....", ".#.."], 5),
    " ": ([], 3),
}
DESCENDS = {"g": 2}  # rows below the baseline


def glyph_name(char: str) -> str:
    return {" ": "space", "?": "question"}.get(char, char)


def make_font(path: Path, *, features: str | None = None,
              kern_table: dict[tuple[str, str], int] | None = None) -> Path:
    """Write a TTF with GLYPHS to ``path``: kerning from an OpenType feature file text (GPOS)
    and/or a legacy ``kern`` table of ``{(first, second): font units}``."""
    names = [".notdef", *(glyph_name(c) for c in GLYPHS)]
    builder = FontBuilder(UPEM, isTTF=True)
    builder.setupGlyphOrder(names)
    builder.setupCharacterMap({ord(c): glyph_name(c) for c in GLYPHS})
    outlines, metrics = {".notdef": TTGlyphPen(None).glyph()}, {".notdef": (UNIT * 5, 0)}
    for char, (rows, advance) in GLYPHS.items():
        pen = TTGlyphPen(None)
        top = len(rows) - DESCENDS.get(char, 0)  # squares above the baseline
        for r, row in enumerate(rows):
            for c, bit in enumerate(row):
                if bit == "#":
                    x0, y0 = c * UNIT, (top - r - 1) * UNIT
                    pen.moveTo((x0, y0))
                    pen.lineTo((x0, y0 + UNIT))
                    pen.lineTo((x0 + UNIT, y0 + UNIT))
                    pen.lineTo((x0 + UNIT, y0))
                    pen.closePath()
        glyph = pen.glyph()
        outlines[glyph_name(char)] = glyph
        metrics[glyph_name(char)] = (advance * UNIT, 0)
    builder.setupGlyf(outlines)
    glyf = builder.font["glyf"]
    metrics = {name: (adv, getattr(glyf[name], "xMin", 0)) for name, (adv, _) in metrics.items()}
    builder.setupHorizontalMetrics(metrics)
    builder.setupHorizontalHeader(ascent=ASCENT * UNIT, descent=-DESCENT * UNIT)
    builder.setupNameTable({"familyName": "SinewyTest", "styleName": "Regular"})
    builder.setupOS2(sTypoAscender=ASCENT * UNIT, sTypoDescender=-DESCENT * UNIT,
                     usWinAscent=ASCENT * UNIT, usWinDescent=DESCENT * UNIT)
    builder.setupPost()
    if features:
        addOpenTypeFeaturesFromString(builder.font, features)
    if kern_table:
        table = newTable("kern")
        table.version = 0
        subtable = KernTable_format_0()
        subtable.version, subtable.coverage, subtable.format = 0, 1, 0
        subtable.kernTable = {(glyph_name(a), glyph_name(b)): v for (a, b), v in kern_table.items()}
        table.kernTables = [subtable]
        builder.font["kern"] = table
    builder.save(str(path))
    return path


def cell_alpha(font: Font, code: int) -> np.ndarray:
    """The alpha of a character's cell, cut from the atlas texture by hand (frame = index,
    row-major from the top-left)."""
    index = int(np.flatnonzero(font.codes == code)[0])
    width, height = font.cell
    row, column = divmod(index, font.sheet.columns)
    return font.texture.pixels[row * height:(row + 1) * height,
                               column * width:(column + 1) * width, 3]
