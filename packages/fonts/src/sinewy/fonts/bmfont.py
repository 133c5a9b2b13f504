"""AngelCode BMFont files: the text, XML and binary (version 3) ``.fnt`` descriptors, with their
page images, cut into glyphs and packed again into one grid atlas (one draw per font however
many pages it has).

Pixels: a glyph packed into one channel (``chnl`` 1 blue, 2 green, 4 red, 8 alpha) becomes
white with that channel as its coverage; otherwise a page with alpha is taken as it is (RGBA),
and a page without alpha gives its grey level as coverage.

Files are untrusted: only the pages that glyphs use are decoded (at most ``MAX_PAGES`` named,
within one pixel budget, ``MAX_IMAGE_PIXELS``, together), page files must be regular files
inside the font's folder, and numbers are 32-bit.
"""

from __future__ import annotations

import re
import struct
import xml.etree.ElementTree as ElementTree
from pathlib import Path
from typing import Any

import numpy as np
from sinewy.core.app import resolve_path
from sinewy.core.assets import MAX_IMAGE_PIXELS
from sinewy.core.paths import MissingFileError, OutsideFolderError, read_bounded, resolve_inside
from sinewy.fonts.atlas import NEWLINE, Font, FontError, GlyphImage
from sinewy.render.material import TextureError, open_image

MAX_PAGES = 256  # page lines a font may have (only the pages its glyphs use are decoded)
MAX_FNT_BYTES = 16 << 20  # a descriptor file
CHAR_FIELDS = ("id", "x", "y", "width", "height", "xoffset", "yoffset", "xadvance", "page")
_CHANNELS = {1: 2, 2: 1, 4: 0, 8: 3}  # chnl bit -> RGBA channel
_NUMBERS = {
    "common": {"lineHeight", "base"},
    "page": {"id"},
    "char": {*CHAR_FIELDS, "chnl"},
    "kerning": {"first", "second", "amount"},
}
_PAIR = re.compile(r'(\w+)=("[^"]*"|\S*)')
_BINARY_CHAR = struct.Struct("<IHHHHhhhBB")
_BINARY_KERNING = struct.Struct("<IIh")
_BINARY_COMMON = struct.Struct("<HHHHHBBBBB")


class _Description:
    """What a ``.fnt`` says, whatever its encoding: ``common`` fields, page files by id, and
    the ``chars`` and ``kernings`` records (dicts of ints), each with where it was found."""

    def __init__(self) -> None:
        self.common: dict[str, int] = {}
        self.pages: dict[int, str] = {}
        self.chars: list[tuple[str, dict[str, int]]] = []
        self.kernings: list[tuple[str, dict[str, int]]] = []


def load_bmfont(path: str | Path, *, filter: str = "nearest") -> Font:
    """The font of a BMFont descriptor and its pages (paths relative to the ``.fnt``); a
    relative ``path`` is found through ``resolve_path`` (the game's folder)."""
    try:
        path = resolve_path(path, what="BMFont")
    except MissingFileError as exc:
        raise FontError(f"{path}: cannot read the BMFont file ({exc})") from None
    try:
        data = read_bounded(path, max_bytes=MAX_FNT_BYTES, what="")
    except OSError as exc:
        raise FontError(f"{path}: cannot read the BMFont file "
                        f"({exc.strerror.removeprefix(': ').strip()})") from None
    if data.startswith(b"BMF"):
        described = _parse_binary(path, data)
    else:
        try:
            text = data.decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise FontError(f"{path}: neither a binary BMFont nor UTF-8 text ({exc})") from None
        described = _parse_xml(path, text) if text.lstrip().startswith("<") else (
            _parse_text(path, text)
        )
    return _build(path, described, filter)


def _int(path: Path, where: str, field: str, value: str) -> int:
    text = value.strip()
    if len(text) > 12:  # before int(): a 5000-digit number costs time and overflows later
        raise FontError(f"{path}: {where}: {field}={text[:12]}... is out of range "
                        f"({len(text)} characters)")
    try:
        number = int(text)
    except ValueError:
        raise FontError(f"{path}: {where}: {field}={value!r} is not a whole number") from None
    if not -(1 << 31) <= number < 1 << 31:
        raise FontError(f"{path}: {where}: {field}={number} is out of range (32-bit)")
    return number


def _record(path: Path, where: str, fields: dict[str, str], kind: str) -> dict[str, int]:
    """The whole-number fields of a record that the loader uses (others, like a ``letter=``
    some exporters add, are left alone)."""
    return {name: _int(path, where, name, value) for name, value in fields.items()
            if name in _NUMBERS[kind]}


def _store(path: Path, described: _Description, kind: str, where: str,
           fields: dict[str, str]) -> None:
    if kind == "common":
        described.common = _record(path, where, fields, kind)
    elif kind == "page":
        page = _record(path, where, fields, kind)
        if "id" not in page or "file" not in fields:
            raise FontError(f"{path}: {where}: a page needs id= and file=")
        described.pages[page["id"]] = fields["file"]
    elif kind == "char":
        described.chars.append((where, _record(path, where, fields, kind)))
    elif kind == "kerning":
        described.kernings.append((where, _record(path, where, fields, kind)))


def _parse_text(path: Path, text: str) -> _Description:
    described = _Description()
    for number, line in enumerate(text.splitlines(), 1):
        kind, _, rest = line.strip().partition(" ")
        if kind in ("common", "page", "char", "kerning"):
            fields = {key: value.strip('"') for key, value in _PAIR.findall(rest)}
            _store(path, described, kind, f"line {number}", fields)
        elif kind not in ("", "info", "chars", "kernings"):
            raise FontError(f"{path}: line {number}: unknown BMFont tag {kind!r}")
    return described


def _parse_xml(path: Path, text: str) -> _Description:
    try:
        root = ElementTree.fromstring(text)
    except ElementTree.ParseError as exc:
        raise FontError(f"{path}: not well-formed BMFont XML ({exc})") from None
    if root.tag != "font":
        raise FontError(f"{path}: the XML root is <{root.tag}>, expected <font>")
    described = _Description()
    seen: dict[str, int] = {}
    for element in root.iter():
        seen[element.tag] = seen.get(element.tag, 0) + 1
        if element.tag in _NUMBERS:
            where = f"<{element.tag}> number {seen[element.tag]}"
            _store(path, described, element.tag, where, dict(element.attrib))
    return described


def _parse_binary(path: Path, data: bytes) -> _Description:
    if len(data) < 4 or data[3] != 3:
        version = data[3] if len(data) > 3 else "missing"
        raise FontError(f"{path}: binary BMFont version {version}, expected 3")
    described, offset = _Description(), 4
    while offset < len(data):
        if offset + 5 > len(data):
            raise FontError(f"{path}: offset {offset}: a block header cut short")
        kind, size = data[offset], int.from_bytes(data[offset + 1 : offset + 5], "little")
        start, offset = offset + 5, offset + 5 + size
        if offset > len(data):
            raise FontError(
                f"{path}: offset {start - 5}: block {kind} of {size} bytes runs past the end "
                f"of the file ({len(data)} bytes)"
            )
        _binary_block(path, described, kind, data[start:offset], start)
    return described


def _binary_block(path: Path, described: _Description, kind: int, block: bytes,
                  start: int) -> None:
    def records(layout: struct.Struct, what: str) -> list[tuple[int, ...]]:
        if len(block) % layout.size:
            raise FontError(f"{path}: offset {start}: {what} block of {len(block)} bytes, "
                            f"expected a multiple of {layout.size}")
        return [layout.unpack_from(block, i) for i in range(0, len(block), layout.size)]

    if kind == 2:
        if len(block) < _BINARY_COMMON.size:
            raise FontError(f"{path}: offset {start}: common block of {len(block)} bytes, "
                            f"expected {_BINARY_COMMON.size}")
        values = _BINARY_COMMON.unpack_from(block)
        names = ("lineHeight", "base", "scaleW", "scaleH", "pages", "bitField", "alphaChnl")
        described.common = dict(zip(names, values, strict=False))
    elif kind == 3:
        names = block.split(b"\0")[:-1] if block.endswith(b"\0") else None
        if names is None:
            raise FontError(f"{path}: offset {start}: page names must end with a zero byte")
        described.pages = {i: name.decode("utf-8", "replace") for i, name in enumerate(names)}
    elif kind == 4:
        for i, values in enumerate(records(_BINARY_CHAR, "chars")):
            where = f"offset {start + i * _BINARY_CHAR.size}"
            described.chars.append((where, dict(zip((*CHAR_FIELDS, "chnl"), values, strict=True))))
    elif kind == 5:
        for i, (first, second, amount) in enumerate(records(_BINARY_KERNING, "kerning")):
            where = f"offset {start + i * _BINARY_KERNING.size}"
            described.kernings.append((where, {"first": first, "second": second,
                                               "amount": amount}))
    elif kind != 1:
        raise FontError(f"{path}: offset {start - 5}: unknown block type {kind}, expected 1-5")


def _build(path: Path, described: _Description, filter: str) -> Font:
    common = described.common
    for field in ("lineHeight", "base"):
        if field not in common:
            raise FontError(f"{path}: the common line has no {field}=")
    if len(described.pages) > MAX_PAGES:
        raise FontError(f"{path}: {len(described.pages)} pages, at most {MAX_PAGES}")
    pages = _Pages(path, described.pages)
    glyphs = []
    for where, char in described.chars:
        missing = [field for field in CHAR_FIELDS if field not in char]
        if missing:
            raise FontError(f"{path}: {where}: char lacks {', '.join(missing)}")
        if char["id"] == NEWLINE:
            continue  # a newline always breaks the line
        if char["page"] not in described.pages:
            raise FontError(f"{path}: {where}: char {char['id']} is on page {char['page']}, "
                            f"which the file does not name (it has {sorted(described.pages)})")
        glyphs.append(_glyph(path, where, char, pages[char["page"]], common["base"]))
    kerning: dict[tuple[int, int], float] = {}
    for where, pair in described.kernings:
        if not {"first", "second", "amount"} <= pair.keys():
            raise FontError(f"{path}: {where}: a kerning needs first=, second= and amount=")
        key = (pair["first"], pair["second"])
        kerning[key] = kerning.get(key, 0) + pair["amount"]
    base, line_height = common["base"], common["lineHeight"]
    if line_height < 0 or base < 0:
        raise FontError(f"{path}: lineHeight {line_height} and base {base} must be >= 0")
    try:
        return Font(path.name, glyphs, ascent=base, descent=max(line_height - base, 0),
                    line_height=line_height, kerning=kerning, filter=filter)
    except FontError as exc:  # named by the font's name: name the file
        raise FontError(f"{path}: {str(exc).removeprefix(f'{path.name}: ')}") from None


class _Pages:
    """The page images of a font, each decoded when a glyph first needs it (never the unused
    ones), all within one pixel budget together, read only from inside the font's folder."""

    def __init__(self, path: Path, files: dict[int, str]) -> None:
        self.path, self.files = path, files
        self.decoded: dict[int, np.ndarray] = {}
        self.pixels = 0

    def __getitem__(self, page: int) -> np.ndarray:
        if page not in self.decoded:
            self.decoded[page] = self._read(page, self.files[page])
        return self.decoded[page]

    def _read(self, page: int, file: str) -> np.ndarray:
        """A page as (h, w, 4) RGBA, or (h, w) grey where it has no alpha."""
        path = self.path
        if "\0" in file:
            raise FontError(f"{path}: page {page} file name holds a NUL byte ({file!r})")
        try:
            found = resolve_inside(path.parent, file, what="page image")
        except OutsideFolderError as exc:
            raise FontError(f"{path}: {exc} (pages must be inside the font's folder)") from None
        if not found.exists():
            raise FontError(f"{path}: page image {file!r} not found in the font's folder")
        try:
            with open_image(found, f"page image {file!r}") as image:
                self.pixels += image.size[0] * image.size[1]
                if self.pixels > MAX_IMAGE_PIXELS:
                    raise FontError(f"{path}: the pages used have more than the "
                                    f"{MAX_IMAGE_PIXELS} pixels a font's pages may have")
                alpha = "A" in image.getbands() or "transparency" in image.info
                return np.asarray(image.convert("RGBA" if alpha else "L"))
        except TextureError as exc:
            raise FontError(f"{path}: {exc}") from None


def _glyph(path: Path, where: str, char: dict[str, Any], page: np.ndarray, base: int) -> GlyphImage:
    x, y, w, h = char["x"], char["y"], char["width"], char["height"]
    height, width = page.shape[:2]
    if min(x, y, w, h) < 0 or x + w > width or y + h > height:
        raise FontError(f"{path}: {where}: char {char['id']} at {x},{y} of {w}x{h} is outside its "
                        f"page of {width}x{height}")
    pixels = page[y : y + h, x : x + w]
    channel = _CHANNELS.get(char.get("chnl", 15))
    if pixels.ndim == 3 and channel is not None:
        pixels = pixels[..., channel]
    return GlyphImage(char["id"], np.ascontiguousarray(pixels), char["xoffset"],
                      base - char["yoffset"], float(char["xadvance"]))
