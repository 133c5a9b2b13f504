"""BMFont files in their three encodings, written here by hand from one description, with two
page images; glyphs, metrics and kerning as written; errors naming the file and the place."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fontmaker import BASE, CHARS, LINE, binary_fnt, cell_alpha, text_fnt, write_pages, xml_fnt
from sinewy.fonts import Font, FontError, load_font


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
