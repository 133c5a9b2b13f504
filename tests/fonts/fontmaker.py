"""Fonts made in code for the tests.

TrueType (fontTools): each glyph is bit rows whose ``#`` are squares of ``UNIT`` font units, so
at ``PIXELS`` pixels per em every square is exactly one pixel and the expected bitmap is known
without any rasteriser. BMFont: one description written as text, XML or binary, with two grey
page images of random ink."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
from fontTools.feaLib.builder import addOpenTypeFeaturesFromString
from fontTools.fontBuilder import FontBuilder
from fontTools.pens.ttGlyphPen import TTGlyphPen
from fontTools.ttLib import newTable
from fontTools.ttLib.tables._k_e_r_n import KernTable_format_0
from PIL import Image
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


BASE, LINE = 9, 12
# id, x, y, width, height, xoffset, yoffset, xadvance, page
CHARS = [
    (65, 0, 0, 5, 7, 0, 2, 6, 0),
    (66, 6, 0, 4, 9, 1, 0, 6, 0),
    (32, 0, 0, 0, 0, 0, 0, 4, 0),
    (63, 2, 3, 3, 5, 0, 4, 5, 1),
]
KERNINGS = [(65, 66, -1), (66, 63, 2)]


def pages() -> list[np.ndarray]:
    """Two grey pages of distinct random ink."""
    rng = np.random.default_rng(7)
    return [rng.integers(1, 256, (16, 16), dtype=np.uint8) for _ in range(2)]


def write_pages(folder: Path, mode: str = "L") -> list[np.ndarray]:
    drawn = pages()
    for i, page in enumerate(drawn):
        image = Image.fromarray(page)
        if mode == "LA":
            image = Image.merge("LA", (Image.new("L", image.size, 200), image))
        image.save(folder / f"page {i}.png")
    return drawn


def text_fnt(chars=CHARS, kernings=KERNINGS, extra: str = "") -> str:
    lines = ['info face="Test Face" size=12 bold=0 italic=0 charset="" padding=0,0,0,0',
             f"common lineHeight={LINE} base={BASE} scaleW=16 scaleH=16 pages=2 packed=0",
             'page id=0 file="page 0.png"', 'page id=1 file="page 1.png"',
             f"chars count={len(chars)}"]
    names = ("id", "x", "y", "width", "height", "xoffset", "yoffset", "xadvance", "page")
    for char in chars:
        fields = " ".join(f"{n}={v}" for n, v in zip(names, char, strict=True))
        lines.append(f'char {fields} chnl=15 letter="{chr(char[0])}"')
    lines.append(f"kernings count={len(kernings)}")
    lines += [f"kerning first={a} second={b} amount={k}" for a, b, k in kernings]
    return "\n".join(lines) + "\n" + extra


def xml_fnt() -> str:
    names = ("id", "x", "y", "width", "height", "xoffset", "yoffset", "xadvance", "page")
    chars = "".join(
        "<char " + " ".join(f'{n}="{v}"' for n, v in zip(names, c, strict=True)) + ' chnl="15"/>'
        for c in CHARS)
    kernings = "".join(f'<kerning first="{a}" second="{b}" amount="{k}"/>' for a, b, k in KERNINGS)
    return (f'<?xml version="1.0"?><font><info face="Test Face" size="12"/>'
            f'<common lineHeight="{LINE}" base="{BASE}" scaleW="16" scaleH="16" pages="2"/>'
            '<pages><page id="0" file="page 0.png"/><page id="1" file="page 1.png"/></pages>'
            f'<chars count="{len(CHARS)}">{chars}</chars><kernings>{kernings}</kernings></font>')


def binary_fnt(version: int = 3) -> bytes:
    def block(kind: int, payload: bytes) -> bytes:
        return bytes([kind]) + struct.pack("<I", len(payload)) + payload

    info = struct.pack("<hBBHBBBBBBBB", 12, 0, 0, 100, 1, 0, 0, 0, 0, 1, 1, 0) + b"Test Face\0"
    common = struct.pack("<HHHHHBBBBB", LINE, BASE, 16, 16, 2, 0, 0, 0, 0, 0)
    names = b"page 0.png\0page 1.png\0"
    chars = b"".join(struct.pack("<IHHHHhhhBB", *c, 15) for c in CHARS)
    kernings = b"".join(struct.pack("<IIh", *k) for k in KERNINGS)
    return (b"BMF" + bytes([version]) + block(1, info) + block(2, common) + block(3, names)
            + block(4, chars) + block(5, kernings))
