"""Hostile TrueType / WOFF files made in code: a glyph far larger than its em, GPOS pair
kerning whose shared offsets or zero-sized value records make a small table decompile to
billions of records, a WOFF whose table inflates to far more than the file."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

from fontTools.fontBuilder import FontBuilder
from fontTools.pens.ttGlyphPen import TTGlyphPen
from fontTools.ttLib import TTFont
from fontTools.ttLib.tables.DefaultTable import DefaultTable


def font(path: Path, *, upem: int = 1000, side: int = 500, gpos: bytes | None = None,
         flavor: str | None = None, at: int = 0) -> Path:
    """A font mapping A-Z to one square glyph of ``side`` units (``upem`` units per em), but B
    to a copy of it ``at`` units right of and above the pen, with ``gpos`` as its raw GPOS
    table."""
    names = [".notdef", "square", "moved"]
    builder = FontBuilder(upem, isTTF=True)
    builder.setupGlyphOrder(names)
    builder.setupCharacterMap({code: "moved" if code == 66 else "square"
                               for code in range(65, 91)})
    outlines = {".notdef": TTGlyphPen(None).glyph()}
    for name, shift in (("square", 0), ("moved", at)):
        pen = TTGlyphPen(None)
        pen.moveTo((shift, shift))
        pen.lineTo((shift, shift + side))
        pen.lineTo((shift + side, shift + side))
        pen.lineTo((shift + side, shift))
        pen.closePath()
        outlines[name] = pen.glyph()
    builder.setupGlyf(outlines)
    builder.setupHorizontalMetrics({".notdef": (upem // 2, 0), "square": (upem, 0),
                                    "moved": (upem, at)})
    builder.setupHorizontalHeader(ascent=upem, descent=0)
    builder.setupNameTable({"familyName": "Bomb", "styleName": "Regular"})
    builder.setupOS2(sTypoAscender=upem, usWinAscent=upem)
    builder.setupPost()
    if gpos is not None:
        table = DefaultTable("GPOS")
        table.data = gpos
        builder.font["GPOS"] = table
    if flavor:
        builder.font.flavor = flavor
    builder.save(str(path))
    return path


def gpos(subtable: bytes) -> bytes:
    """A GPOS table whose ``kern`` feature is one pair-adjustment lookup of ``subtable``."""
    script_list = struct.pack(">H", 0)
    feature_list = struct.pack(">H4sH", 1, b"kern", 8) + struct.pack(">HHH", 0, 1, 0)
    lookup = struct.pack(">HHHH", 2, 0, 1, 8) + subtable
    lookup_list = struct.pack(">HH", 1, 4) + lookup
    header = 10
    offsets = (header, header + len(script_list), header + len(script_list) + len(feature_list))
    return (struct.pack(">HHHHH", 1, 0, *offsets) + script_list + feature_list + lookup_list)


def shared_pair_sets(firsts: int = 25000, records: int = 20000) -> bytes:
    """Format 1: ``firsts`` covered glyphs whose pair sets are all one set of ``records``."""
    head = 10 + 2 * firsts
    coverage = struct.pack(">HHHHH", 2, 1, 0, firsts - 1, 0)
    pair_set = struct.pack(">H", records) + b"".join(
        struct.pack(">Hh", i % 65535, -10) for i in range(records))
    return (struct.pack(">HHHHH", 1, head, 4, 0, firsts)
            + struct.pack(f">{firsts}H", *([head + len(coverage)] * firsts)) + coverage
            + pair_set)


def empty_class_records(classes: int = 65535) -> bytes:
    """Format 2 with ``classes`` x ``classes`` value records of zero bytes each."""
    coverage = struct.pack(">HHHHH", 2, 1, 0, 65534, 0)
    class_def = struct.pack(">HH", 2, 0)
    head = 16
    return (struct.pack(">HHHHHHHH", 2, head + 4, 0, 0, head, head, classes, classes)
            + class_def + coverage)


def woff_bomb(path: Path, inflated: int) -> Path:
    """A WOFF holding the tables of a small font plus one table of ``inflated`` zero bytes."""
    plain = path.with_suffix(".ttf")
    font(plain)
    ttf = TTFont(str(plain))
    tables = {tag: ttf.getTableData(tag) for tag in ttf.reader.tables}
    packed = zlib.compressobj(9)
    zeros = b"".join(packed.compress(bytes(1 << 20)) for _ in range(inflated >> 20))
    zeros += packed.flush()
    entries, body = [], b""
    start = 44 + 20 * (len(tables) + 1)
    for tag in sorted([*tables, "zzzz"]):
        data, original = (zeros, inflated) if tag == "zzzz" else (tables[tag], len(tables[tag]))
        stored = data if tag == "zzzz" or len(zlib.compress(data)) >= len(data) else \
            zlib.compress(data)
        entries.append(struct.pack(">4sIIII", tag.encode(), start + len(body), len(stored),
                                   original, 0))
        body += stored + bytes(-len(stored) % 4)
    total = 12 + 16 * len(entries) + inflated + sum(
        len(data) + (-len(data) % 4) for data in tables.values())
    header = struct.pack(">4s4sIHHIHHIIIII", b"wOFF", b"\0\1\0\0", start + len(body),
                         len(entries), 0, total, 1, 0, 0, 0, 0, 0, 0)
    path.write_bytes(header + b"".join(entries) + body)
    return path
