"""BMFont files in their three encodings, written here by hand from one description, with two
page images; glyphs, metrics and kerning as written; errors naming the file and the place."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest
from fontmaker import cell_alpha
from PIL import Image
from sinewy.fonts import Font, FontError, load_font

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


def check_font(font: Font, drawn: list[np.ndarray]) -> None:
    assert (font.ascent, font.descent, font.line_height) == (BASE, LINE - BASE, LINE)
    assert font.kerning == {(65, 66): -1.0, (66, 63): 2.0}
    for code, x, y, w, h, xoffset, yoffset, xadvance, page in CHARS:
        index = int(np.flatnonzero(font.codes == code)[0])
        assert font.advance[index] == xadvance
        alpha = cell_alpha(font, code)
        height = font.cell[1]
        # the glyph's top-left in its cell: the pen (origin) plus its offsets, rows going down
        col = font.origin[0] + xoffset
        row = height - font.origin[1] - (BASE - yoffset)
        expected = np.zeros_like(alpha)
        expected[row:row + h, col:col + w] = drawn[page][y:y + h, x:x + w]
        assert np.array_equal(alpha, expected), chr(code)


@pytest.mark.parametrize("encoding", ["text", "xml", "binary"])
def test_each_encoding_gives_the_same_font(tmp_path: Path, encoding: str) -> None:
    drawn = write_pages(tmp_path)
    path = tmp_path / "test.fnt"
    content = {"text": text_fnt, "xml": xml_fnt, "binary": binary_fnt}[encoding]()
    if isinstance(content, str):
        path.write_text(content)
    else:
        path.write_bytes(content)
    check_font(load_font(path), drawn)


def test_page_with_alpha_keeps_its_colours_unless_a_channel_is_named(tmp_path: Path) -> None:
    drawn = write_pages(tmp_path, mode="LA")
    path = tmp_path / "test.fnt"
    path.write_text(text_fnt())
    font = Font.from_bmfont(path)
    check_font(font, drawn)  # chnl=15 with alpha: the page's alpha is the glyph's
    assert set(np.unique(font.texture.pixels[..., 0])) == {200, 255}  # its grey, kept
    path.write_text(text_fnt().replace("chnl=15", "chnl=4"))  # red: the page's grey level
    font = Font.from_bmfont(path)
    assert np.all(font.texture.pixels[..., :3] == 255)
    assert set(np.unique(font.texture.pixels[..., 3])) == {0, 200}


@pytest.mark.parametrize(("change", "message"), [
    (lambda t: t.replace('file="page 1.png"', 'file="gone.png"'),
     r"page image 'gone\.png' not found"),
    (lambda t: t.replace("x=6 y=0 width=4", "x=14 y=0 width=4"),
     r"line 7: char 66 at 14,0 of 4x9 is outside its page of 16x16"),
    (lambda t: t.replace("xadvance=6", "xadvance=six"),
     r"line 6: xadvance='six' is not a whole number"),
    (lambda t: t.replace("page=1", "page=5"), r"line 9: char 63 is on page 5, which the file"),
    (lambda t: t + "glyph id=1\n", r"line 13: unknown BMFont tag 'glyph'"),
    (lambda t: t.replace(f" base={BASE}", ""), "the common line has no base="),
    (lambda t: t.replace(" xoffset=1", ""), "line 7: char lacks xoffset"),
    (lambda t: t.replace("amount=2", ""), "line 12: a kerning needs"),
])
def test_bad_text_files_are_named_with_the_line(tmp_path: Path, change, message: str) -> None:
    write_pages(tmp_path)
    path = tmp_path / "bad.fnt"
    path.write_text(change(text_fnt()))
    with pytest.raises(FontError, match=rf"bad\.fnt: .*{message}"):
        load_font(path)


def test_bad_binary_and_xml_files_are_named(tmp_path: Path) -> None:
    write_pages(tmp_path)
    path = tmp_path / "bad.fnt"
    good = binary_fnt()
    cases = [
        (binary_fnt(version=2), "binary BMFont version 2, expected 3"),
        (good[:-7], r"offset \d+: block 5 of 20 bytes runs past the end"),
        (good[:-25] + b"\x05\x07\x00\x00\x00" + b"\0" * 7, "kerning block of 7 bytes, expected a"),
        (good + b"\x09\x00\x00\x00\x00", r"unknown block type 9"),
        (good + b"\x05\x01", "a block header cut short"),
        (b"<font><common lineHeight='1'", "not well-formed BMFont XML"),
        (b"<root/>", "the XML root is <root>, expected <font>"),
        (b"\xff\xfe\x00junk", "neither a binary BMFont nor UTF-8 text"),
    ]
    for data, message in cases:
        path.write_bytes(data)
        with pytest.raises(FontError, match=rf"bad\.fnt: .*{message}"):
            load_font(path)
    with pytest.raises(FontError, match=r"nothing\.fnt: cannot read the BMFont file"):
        load_font(tmp_path / "nothing.fnt")
    with pytest.raises(FontError, match="has its own pixel size"):
        load_font(tmp_path / "bad.fnt", 12)
