"""Hostile BMFont files: only the pages glyphs use are decoded, page count and sizes are bounded,
page files stay in the font's folder and are regular files, and absurd numbers or names are one
line naming the file. Also the ``chnl`` rule on coloured pages (a red/blue swap is caught)."""

from __future__ import annotations

import os
import tracemalloc
from pathlib import Path

import crafted_images
import numpy as np
import pytest
from fontmaker import binary_fnt, cell_alpha, text_fnt, write_pages
from hang_guard import raised_within
from PIL import Image
from sinewy.fonts import Font, FontError, load_font
from sinewy.fonts.bmfont import MAX_FNT_BYTES, MAX_PAGES


def test_only_the_pages_glyphs_use_are_decoded(tmp_path: Path) -> None:
    write_pages(tmp_path)
    (tmp_path / "bomb.png").write_bytes(crafted_images.png(8192, 8192))  # 256 MB decoded
    extra = "".join(f'page id={i} file="bomb.png"\n' for i in range(2, 40))
    path = tmp_path / "f.fnt"
    path.write_text(text_fnt().replace('page id=1 file="page 1.png"',
                                       'page id=1 file="page 1.png"\n' + extra))
    tracemalloc.start()
    try:
        font = load_font(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert len(font.codes) == 4
    assert peak < 32 << 20  # no unused page was decoded


def test_too_many_pages_are_refused_before_any_is_read(tmp_path: Path) -> None:
    pages = "".join(f'page id={i} file="p{i}.png"\n' for i in range(MAX_PAGES + 1))
    path = tmp_path / "many.fnt"
    path.write_text(f"common lineHeight=12 base=9\n{pages}")
    with pytest.raises(FontError, match=rf"many\.fnt: {MAX_PAGES + 1} pages, at most "
                                        rf"{MAX_PAGES}"):
        load_font(path)


@pytest.mark.parametrize("name", ["../secret.png", "..\\secret.png", "{root}/secret.png",
                                  "sub/../../secret.png"])
def test_page_files_stay_in_the_fonts_folder(tmp_path: Path, name: str) -> None:
    (tmp_path / "font").mkdir()
    write_pages(tmp_path)  # the pages exist, but outside the font's folder
    Image.fromarray(np.full((16, 16), 9, np.uint8)).save(tmp_path / "secret.png")
    path = tmp_path / "font" / "f.fnt"
    path.write_text(text_fnt().replace('"page 0.png"', f'"{name.format(root=tmp_path)}"'))
    with pytest.raises(FontError) as error:
        load_font(path)
    message = str(error.value)
    assert message.startswith(f"{path}: ") and "page" in message
    (tmp_path / "secret.png").unlink()
    with pytest.raises(FontError) as again:
        load_font(path)
    assert str(again.value) == message  # no hint of whether the file outside exists


def test_a_fifo_page_is_refused_without_hanging(tmp_path: Path) -> None:
    write_pages(tmp_path)
    (tmp_path / "page 0.png").unlink()
    os.mkfifo(tmp_path / "page 0.png")
    path = tmp_path / "f.fnt"
    path.write_text(text_fnt())
    error = raised_within(lambda: load_font(path))
    assert isinstance(error, FontError) and "not a regular file" in str(error)


def test_a_page_over_the_pixel_budget_is_refused(tmp_path: Path) -> None:
    write_pages(tmp_path)
    (tmp_path / "page 0.png").write_bytes(crafted_images.png(8192, 8193))
    path = tmp_path / "f.fnt"
    path.write_text(text_fnt())
    with pytest.raises(FontError, match=r"f\.fnt: page image 'page 0\.png': .*8192x8193 pixels, "
                                        "more than"):
        load_font(path)


@pytest.mark.parametrize("change, message", [
    (lambda t: t.replace("xadvance=6", "xadvance=" + "9" * 400), "xadvance=.* is out of range"),
    (lambda t: t.replace("x=6 y=0", "x=" + "9" * 400 + " y=0"), "x=.* is out of range"),
    (lambda t: t.replace("page id=1", "page id=" + "1" * 400), "id=.* is out of range"),
    (lambda t: t.replace("lineHeight=12", "lineHeight=" + "9" * 5000), "lineHeight=.* out of"),
    (lambda t: t.replace('"page 1.png"', '"page\0 1.png"'), "page 1 file name holds a NUL"),
])
def test_absurd_numbers_and_names_are_one_line(tmp_path: Path, change, message: str) -> None:
    write_pages(tmp_path)
    path = tmp_path / "bad.fnt"
    path.write_text(change(text_fnt()))
    with pytest.raises(FontError, match=rf"^{tmp_path}/bad\.fnt: .*{message}") as error:
        load_font(path)
    assert "\n" not in str(error.value) and len(str(error.value)) < 400


def test_a_binary_page_name_holding_nul_is_named(tmp_path: Path) -> None:
    write_pages(tmp_path)
    data = binary_fnt().replace(b"page 1.png\0", b"page\0.png\0\0")
    path = tmp_path / "bad.fnt"
    path.write_bytes(data)
    with pytest.raises(FontError, match=r"bad\.fnt: "):
        load_font(path)


def test_chnl_takes_the_named_channel_of_a_coloured_page(tmp_path: Path) -> None:
    """A page whose red, green, blue and alpha differ: ``chnl`` 1 is blue, 2 green, 4 red,
    8 alpha (BMFont's bits), as the glyph's coverage, drawn white."""
    rng = np.random.default_rng(3)
    rgba = rng.integers(1, 256, (16, 16, 4), dtype=np.uint8)
    Image.fromarray(rgba, "RGBA").save(tmp_path / "page 0.png")
    Image.fromarray(rgba, "RGBA").save(tmp_path / "page 1.png")
    x, y, w, h = 6, 0, 4, 9  # char 66 in fontmaker.CHARS
    for bit, channel in ((1, 2), (2, 1), (4, 0), (8, 3)):
        path = tmp_path / f"c{bit}.fnt"
        path.write_text(text_fnt().replace("chnl=15", f"chnl={bit}"))
        font = Font.from_bmfont(path)
        alpha = cell_alpha(font, 66)
        inked = alpha[alpha > 0]
        expected = rgba[y:y + h, x:x + w, channel]
        assert sorted(inked.tolist()) == sorted(expected.ravel().tolist()), bit


def test_a_huge_or_special_descriptor_is_refused_before_reading(tmp_path: Path) -> None:
    path = tmp_path / "big.fnt"
    with open(path, "wb") as file:
        file.truncate(MAX_FNT_BYTES + 1)
    with pytest.raises(FontError, match=rf"big\.fnt: cannot read the BMFont file "
                                        rf"\({MAX_FNT_BYTES + 1} bytes, more than"):
        load_font(path)
    os.mkfifo(tmp_path / "pipe.fnt")
    error = raised_within(lambda: load_font(tmp_path / "pipe.fnt"))
    assert isinstance(error, FontError), error
