"""TrueType/OpenType fonts: glyphs rasterised by FreeType at a pixel size, kerning read with
fontTools (the GPOS ``kern`` feature's pair adjustments, else the legacy ``kern`` table).

No shaping: each character is one glyph (arcade text, Latin scripts), so a text change is array
work over pooled glyphs rather than a shaping run per frame.
"""

from __future__ import annotations

import errno
import io
from collections.abc import Collection, Iterable
from pathlib import Path
from typing import Any

import freetype
import numpy as np
from fontTools.ttLib import TTFont
from sinewy.core.app import resolve_path
from sinewy.core.paths import MissingFileError, read_bounded
from sinewy.fonts.atlas import NEWLINE, Font, FontError, GlyphImage
from sinewy.fonts.gpos import gpos_kerning

MAX_SIZE = 1024  # pixels per em
MAX_FONT_BYTES = 64 << 20  # a font file, and a WOFF / WOFF2 font once decompressed
MAX_GLYPH_EMS = 4  # a glyph's bitmap may be this many em wide and tall (checked before drawing)
MAX_PAIRS = 1 << 20  # kerning pairs between the characters asked for


def load_truetype(
    path: str | Path, size: int, *, chars: Iterable[str], antialias: bool = True,
    filter: str = "nearest", face: int = 0,
) -> Font:
    """The atlas of ``chars`` (those the font has) at ``size`` pixels per em, from face ``face``
    of a collection (``.ttc``; 0 for a single font). A relative ``path`` is found through
    ``resolve_path`` (the game's folder)."""
    path = _resolved(path)
    if isinstance(size, bool) or not isinstance(size, int) or not 1 <= size <= MAX_SIZE:
        raise FontError(f"{path}: size {size!r}, expected whole pixels from 1 to {MAX_SIZE}")
    if isinstance(face, bool) or not isinstance(face, int) or face < 0:
        raise FontError(f"{path}: face {face!r}, expected a face index >= 0")
    codes = sorted({ord(c) for c in chars} - {NEWLINE})
    data = _read(path)
    loaded = _face(path, data, size, face)
    render = freetype.FT_RENDER_MODE_NORMAL if antialias else freetype.FT_RENDER_MODE_MONO
    flags = freetype.FT_LOAD_TARGET_NORMAL if antialias else freetype.FT_LOAD_TARGET_MONO
    limit = MAX_GLYPH_EMS * size + 2
    glyphs, names = [], {}
    for code in codes:
        index = loaded.get_char_index(code)
        if not index:
            continue  # not in the font: drawn as the replacement character
        try:
            loaded.load_glyph(index, flags)  # the outline and its metrics, not yet pixels
            slot = loaded.glyph
            width, height = -(-slot.metrics.width // 64) + 2, -(-slot.metrics.height // 64) + 2
            if width > limit or height > limit:
                raise FontError(
                    f"{path}: character {code} (U+{code:04X}) is {width - 2}x{height - 2} "
                    f"pixels at size {size}, more than {MAX_GLYPH_EMS} em each way")
            x, y = slot.metrics.horiBearingX // 64, slot.metrics.horiBearingY // 64
            if max(abs(x), abs(y), abs(y - height)) > limit:  # every cell would be that large
                raise FontError(
                    f"{path}: character {code} (U+{code:04X}) is drawn {x}, {y} pixels from its "
                    f"pen at size {size}, more than {MAX_GLYPH_EMS} em")
            slot.render(render)
        except freetype.FT_Exception as exc:
            raise FontError(
                f"{path}: cannot render character {code} (U+{code:04X}): {exc}"
            ) from None
        glyphs.append(GlyphImage(code, _pixels(slot.bitmap), slot.bitmap_left, slot.bitmap_top,
                                 slot.advance.x / 64))
        names[code] = index
    if not glyphs:
        raise FontError(f"{path}: has none of the {len(codes)} characters asked for")
    metrics = loaded.size
    scale = size / loaded.units_per_EM
    kerning = {pair: units * scale
               for pair, units in font_kerning(path, data, names, face).items()}
    name = f"{path.name} {size}px"
    try:
        return Font(name, glyphs, ascent=metrics.ascender / 64, descent=-metrics.descender / 64,
                    line_height=metrics.height / 64, kerning=kerning, filter=filter)
    except FontError as exc:  # named by the font's name: name the file
        raise FontError(f"{path}: {str(exc).removeprefix(f'{name}: ')}") from None


def _resolved(path: str | Path) -> Path:
    try:
        return resolve_path(path, what="font")
    except MissingFileError as exc:
        raise FontError(f"{path}: cannot read the font file ({exc})") from None


def _read(path: Path) -> bytes:
    """The file's bytes, at most ``MAX_FONT_BYTES`` (from its size, before reading), and for a
    WOFF / WOFF2 font at most that many once decompressed (from its header)."""
    try:
        data = read_bounded(path, max_bytes=MAX_FONT_BYTES)
    except OSError as exc:
        raise FontError(f"{exc.strerror} (a font file may have at most {MAX_FONT_BYTES})"
                        if exc.errno == errno.EFBIG else f"{path}: cannot read the font file "
                        f"({exc.strerror.removeprefix(f'{path}: ')})") from None
    if data[:4] in (b"wOFF", b"wOF2") and len(data) >= 20:
        inflated = int.from_bytes(data[16:20], "big")  # totalSfntSize
        if data[:4] == b"wOFF":  # and what the table directory says each table inflates to
            count = int.from_bytes(data[12:14], "big")
            inflated = max(inflated, sum(int.from_bytes(data[44 + 20 * i + 12:44 + 20 * i + 16],
                                                        "big") for i in range(count)))
        if inflated > MAX_FONT_BYTES:
            raise FontError(f"{path}: a WOFF font that decompresses to {inflated} bytes, more "
                            f"than the {MAX_FONT_BYTES} a font may have")
    return data


def _face(path: Path, data: bytes, size: int, index: int = 0) -> freetype.Face:
    try:
        face = freetype.Face(io.BytesIO(data), index=index)
        if not face.is_scalable:
            raise FontError(f"{path}: a bitmap-only font; load its bitmaps as a BMFont instead")
        face.set_pixel_sizes(0, size)
    except freetype.FT_Exception as exc:
        raise FontError(
            f"{path}: not a TrueType/OpenType font that FreeType can read ({exc})"
            + (f", or it has no face {index}" if index else "")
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


def font_kerning(path: Path, data: bytes, glyph_of: dict[int, int],
                 face: int = 0) -> dict[tuple[int, int], int]:
    """Horizontal kerning in font units between the characters of ``glyph_of`` (code -> glyph
    index), as harfbuzz applies it: the GPOS ``kern`` feature where the font has one (read in
    bounded work, ``sinewy.fonts.gpos``), else the format 0 subtables of the ``kern`` table."""
    codes_of: dict[int, list[int]] = {}
    for code, index in glyph_of.items():
        codes_of.setdefault(index, []).append(code)
    try:
        font = TTFont(io.BytesIO(data), lazy=True, fontNumber=face)
        by_index = gpos_kerning(font.getTableData("GPOS"), codes_of) if "GPOS" in font else None
        if by_index is None and "kern" in font:
            order = font.getGlyphOrder()
            named = {order[index]: index for index in codes_of}
            by_index = {(named[a], named[b]): value for (a, b), value in
                        _kern_table_pairs(font["kern"], named).items()}
    except Exception as exc:  # fontTools raises many kinds on a damaged table
        raise FontError(
            f"{path}: cannot read its kerning ({type(exc).__name__}: {exc})"
        ) from None
    pairs = sum(len(codes_of[a]) * len(codes_of[b]) for a, b in by_index or {})
    if pairs > MAX_PAIRS:
        raise FontError(f"{path}: {pairs} kerning pairs between the characters asked for, more "
                        f"than {MAX_PAIRS}")
    return {(a, b): value for (first, second), value in (by_index or {}).items()
            for a in codes_of[first] for b in codes_of[second]}


def _kern_table_pairs(table: Any, names: Collection[str]) -> dict[tuple[str, str], int]:
    pairs: dict[tuple[str, str], int] = {}
    for subtable in table.kernTables:
        horizontal = getattr(subtable, "coverage", 1) & 1
        if getattr(subtable, "format", None) != 0 or not horizontal:
            continue
        for (first, second), value in subtable.kernTable.items():
            if first in names and second in names and value:
                pairs[(first, second)] = pairs.get((first, second), 0) + value
    return pairs
