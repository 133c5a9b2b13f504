"""TrueType/OpenType fonts: glyphs rasterised by FreeType at a pixel size, kerning read with
fontTools (the GPOS ``kern`` feature's pair adjustments, else the legacy ``kern`` table).

No shaping: each character is one glyph (arcade text, Latin scripts), so a text change is array
work over pooled glyphs rather than a shaping run per frame.
"""

from __future__ import annotations

import io
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import freetype
import numpy as np
from fontTools.ttLib import TTFont
from sinewy.fonts.atlas import NEWLINE, Font, FontError, GlyphImage

MAX_SIZE = 1024  # pixels per em


def load_truetype(
    path: str | Path, size: int, *, chars: Iterable[str], antialias: bool = True,
    filter: str = "nearest",
) -> Font:
    """The atlas of ``chars`` (those the font has) at ``size`` pixels per em."""
    path = Path(path)
    if isinstance(size, bool) or not isinstance(size, int) or not 1 <= size <= MAX_SIZE:
        raise FontError(f"{path}: size {size!r}, expected whole pixels from 1 to {MAX_SIZE}")
    codes = sorted({ord(c) for c in chars} - {NEWLINE})
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise FontError(f"{path}: cannot read the font file ({exc.strerror})") from None
    face = _face(path, data, size)
    flags = freetype.FT_LOAD_RENDER | (
        freetype.FT_LOAD_TARGET_NORMAL if antialias else freetype.FT_LOAD_TARGET_MONO
    )
    glyphs, names = [], {}
    for code in codes:
        index = face.get_char_index(code)
        if not index:
            continue  # not in the font: drawn as the replacement character
        try:
            face.load_glyph(index, flags)
        except freetype.FT_Exception as exc:
            raise FontError(
                f"{path}: cannot render character {code} (U+{code:04X}): {exc}"
            ) from None
        slot = face.glyph
        glyphs.append(GlyphImage(code, _pixels(slot.bitmap), slot.bitmap_left, slot.bitmap_top,
                                 slot.advance.x / 64))
        names[code] = index
    if not glyphs:
        raise FontError(f"{path}: has none of the {len(codes)} characters asked for")
    metrics = face.size
    scale = size / face.units_per_EM
    kerning = {pair: units * scale for pair, units in font_kerning(path, data, names).items()}
    return Font(
        f"{path.name} {size}px", glyphs, ascent=metrics.ascender / 64,
        descent=-metrics.descender / 64, line_height=metrics.height / 64, kerning=kerning,
        filter=filter,
    )


def _face(path: Path, data: bytes, size: int) -> freetype.Face:
    try:
        face = freetype.Face(io.BytesIO(data))
        if not face.is_scalable:
            raise FontError(f"{path}: a bitmap-only font; load its bitmaps as a BMFont instead")
        face.set_pixel_sizes(0, size)
    except freetype.FT_Exception as exc:
        raise FontError(
            f"{path}: not a TrueType/OpenType font that FreeType can read ({exc})"
        ) from None
    return face


def _pixels(bitmap: Any) -> np.ndarray:
    """A FreeType bitmap as ``(rows, width)`` uint8 coverage (1-bit bitmaps as 0 or 255)."""
    rows, width, pitch = bitmap.rows, bitmap.width, abs(bitmap.pitch)
    if not rows or not width:
        return np.zeros((0, 0), np.uint8)
    raw = np.array(bitmap.buffer, np.uint8).reshape(rows, pitch)
    if bitmap.pixel_mode == freetype.FT_PIXEL_MODE_MONO:
        return np.unpackbits(raw, axis=1)[:, :width] * np.uint8(255)
    return np.ascontiguousarray(raw[:, :width])


def font_kerning(path: Path, data: bytes, glyph_of: dict[int, int]) -> dict[tuple[int, int], int]:
    """Horizontal kerning in font units between the characters of ``glyph_of`` (code -> glyph
    index), as harfbuzz applies it: the GPOS ``kern`` feature where the font has one, else
    the format 0 subtables of the ``kern`` table."""
    try:
        font = TTFont(io.BytesIO(data), lazy=True)
        order = font.getGlyphOrder()
        names: dict[str, list[int]] = {}
        for code, index in glyph_of.items():
            names.setdefault(order[index], []).append(code)
        if "GPOS" in font and _kern_lookups(font["GPOS"].table):
            by_name = _gpos_pairs(font["GPOS"].table, names)
        elif "kern" in font:
            by_name = _kern_table_pairs(font["kern"], names)
        else:
            return {}
    except Exception as exc:  # fontTools raises many kinds on a damaged table
        raise FontError(
            f"{path}: cannot read its kerning ({type(exc).__name__}: {exc})"
        ) from None
    return {(a, b): value for (first, second), value in by_name.items()
            for a in names[first] for b in names[second]}


def _kern_lookups(gpos: Any) -> list[int]:
    if gpos.FeatureList is None or gpos.LookupList is None:
        return []
    return sorted({index for record in gpos.FeatureList.FeatureRecord
                   if record.FeatureTag == "kern" for index in record.Feature.LookupListIndex})


def _gpos_pairs(gpos: Any, names: dict[str, list[int]]) -> dict[tuple[str, str], int]:
    """Pair adjustments (lookup type 2, also inside extension lookups) of the ``kern`` lookups:
    within a lookup the first subtable that covers a pair applies; lookups add up."""
    pairs: dict[tuple[str, str], int] = {}
    for index in _kern_lookups(gpos):
        lookup = gpos.LookupList.Lookup[index]
        covered: set[tuple[str, str]] = set()
        for subtable in lookup.SubTable:
            kind = lookup.LookupType
            if kind == 9:  # extension: the real subtable inside
                kind, subtable = subtable.ExtensionLookupType, subtable.ExtSubTable
            if kind != 2:
                continue
            for pair, value in _pair_subtable(subtable, names):
                if pair not in covered:
                    covered.add(pair)
                    if value:
                        pairs[pair] = pairs.get(pair, 0) + value
    return pairs


def _pair_subtable(subtable: Any, names: dict[str, list[int]]) -> Iterable[tuple[Any, int]]:
    wanted = [name for name in subtable.Coverage.glyphs if name in names]
    if subtable.Format == 1:
        position = {name: i for i, name in enumerate(subtable.Coverage.glyphs)}
        for first in wanted:
            for record in subtable.PairSet[position[first]].PairValueRecord:
                if record.SecondGlyph in names:
                    yield (first, record.SecondGlyph), _x_advance(record.Value1)
    elif subtable.Format == 2:
        first_class = subtable.ClassDef1.classDefs
        second_class = subtable.ClassDef2.classDefs
        for first in wanted:
            row = subtable.Class1Record[first_class.get(first, 0)].Class2Record
            for second in names:
                yield (first, second), _x_advance(row[second_class.get(second, 0)].Value1)


def _x_advance(value: Any) -> int:
    return int(getattr(value, "XAdvance", 0) or 0) if value is not None else 0


def _kern_table_pairs(table: Any, names: dict[str, list[int]]) -> dict[tuple[str, str], int]:
    pairs: dict[tuple[str, str], int] = {}
    for subtable in table.kernTables:
        horizontal = getattr(subtable, "coverage", 1) & 1
        if getattr(subtable, "format", None) != 0 or not horizontal:
            continue
        for (first, second), value in subtable.kernTable.items():
            if first in names and second in names and value:
                pairs[(first, second)] = pairs.get((first, second), 0) + value
    return pairs
