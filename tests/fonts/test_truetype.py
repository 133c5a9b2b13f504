"""TrueType atlases from fonts made in the test (fontmaker): bitmaps, metrics and kerning as
written into the font; errors for files that are not fonts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fontmaker import ASCENT, DESCENDS, DESCENT, GLYPHS, PIXELS, UNIT, UPEM, cell_alpha, make_font
from sinewy.fonts import Font, FontError, load_font

DEJAVU = Path("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf")
FEATURES = """
@round = [o g];
@tall = [H T];
feature kern {
    pos A V -100;
    pos T o -150;
    pos @tall @round -200;
} kern;
"""


@pytest.fixture(scope="module")
def gpos_font(tmp_path_factory) -> Path:
    return make_font(tmp_path_factory.mktemp("ttf") / "gpos.ttf", features=FEATURES)


def expected_ink(char: str, font: Font) -> np.ndarray:
    """Where the glyph's squares are in its cell: drawn from the bit rows, by hand."""
    rows, _ = GLYPHS[char]
    width, height = font.cell
    expected = np.zeros((height, width), bool)
    ox, oy = font.origin
    top = len(rows) - DESCENDS.get(char, 0)  # rows above the baseline
    for r, row in enumerate(rows):
        for c, bit in enumerate(row):
            y_up = top - 1 - r  # the square's row above the baseline
            expected[height - 1 - oy - y_up, ox + c] = bit == "#"
    return expected


@pytest.mark.parametrize("antialias", [True, False])
def test_glyphs_are_rasterised_where_their_outlines_are(gpos_font: Path, antialias: bool) -> None:
    font = Font.from_truetype(gpos_font, PIXELS, antialias=antialias)
    assert sorted(chr(c) for c in font.codes) == sorted(GLYPHS)
    for char in GLYPHS:
        alpha = cell_alpha(font, ord(char))
        assert np.array_equal(alpha > 0, expected_ink(char, font)), char
        assert set(np.unique(alpha)) <= {0, 255}, char  # squares on the pixel grid: no grey
    assert (font.ascent, font.descent, font.line_height) == (ASCENT, DESCENT, ASCENT + DESCENT)
    advances = dict(zip(map(chr, font.codes), font.advance.tolist(), strict=True))
    assert advances == {c: adv * PIXELS * UNIT / UPEM for c, (_, adv) in GLYPHS.items()}


def test_kerning_of_the_gpos_kern_feature_pairs_and_classes(gpos_font: Path) -> None:
    size = 2 * PIXELS
    font = Font.from_truetype(gpos_font, size)
    px = size / UPEM
    # T o: the glyph pair (format 1) comes first in the lookup; T g and H o, g from the classes
    assert font.kerning == {
        (ord("A"), ord("V")): -100 * px,
        (ord("T"), ord("o")): -150 * px,
        (ord("T"), ord("g")): -200 * px,
        (ord("H"), ord("o")): -200 * px,
        (ord("H"), ord("g")): -200 * px,
    }


def test_legacy_kern_table_and_gpos_taking_precedence(tmp_path: Path) -> None:
    legacy = make_font(tmp_path / "kern.ttf", kern_table={("A", "V"): -300, ("T", "o"): -100})
    assert Font.from_truetype(legacy, PIXELS).kerning == {(65, 86): -3.0, (84, 111): -1.0}
    both = make_font(tmp_path / "both.ttf", kern_table={("A", "V"): -300},
                     features="feature kern { pos A V -100; } kern;")
    assert Font.from_truetype(both, PIXELS).kerning == {(65, 86): -1.0}  # as harfbuzz does


def test_characters_not_in_the_font_are_left_out(gpos_font: Path) -> None:
    font = Font.from_truetype(gpos_font, PIXELS, chars="AVxyz")
    assert [chr(c) for c in font.codes] == ["A", "V"]
    assert font.kerning == {(65, 86): -1.0}
    assert font.codes[font.index(np.array([ord("x")], np.uint32))][0] == ord("A")  # no "?"
    with pytest.raises(FontError, match="has none of the 3 characters"):
        Font.from_truetype(gpos_font, PIXELS, chars="xyz")


def test_load_font_picks_the_kind_by_name(gpos_font: Path) -> None:
    assert load_font(gpos_font, PIXELS).name == f"{gpos_font.name} {PIXELS}px"
    with pytest.raises(FontError, match="give the pixel size"):
        load_font(gpos_font)


def test_files_that_are_not_fonts_are_named(tmp_path: Path, gpos_font: Path) -> None:
    with pytest.raises(FontError, match=r"missing\.ttf: cannot read the font file"):
        Font.from_truetype(tmp_path / "missing.ttf", 12)
    junk = tmp_path / "junk.ttf"
    junk.write_bytes(b"this is not a font at all" * 10)
    with pytest.raises(FontError, match=r"junk\.ttf: not a TrueType/OpenType font"):
        Font.from_truetype(junk, 12)
    cut = tmp_path / "cut.ttf"
    cut.write_bytes(gpos_font.read_bytes()[:300])
    with pytest.raises(FontError, match=r"cut\.ttf: "):
        Font.from_truetype(cut, 12)
    for size in (0, -3, 2.5, True, 5000):
        with pytest.raises(FontError, match=rf"gpos\.ttf: size {size!r}, expected whole pixels"):
            Font.from_truetype(gpos_font, size)  # type: ignore[arg-type]


def test_a_damaged_kerning_table_is_named(tmp_path: Path, gpos_font: Path) -> None:
    data = bytearray(gpos_font.read_bytes())
    # the table directory: after 12 bytes, 16 per table (tag, checksum, offset, length)
    count = int.from_bytes(data[4:6], "big")
    for i in range(count):
        entry = 12 + 16 * i
        if data[entry:entry + 4] == b"GPOS":
            offset = int.from_bytes(data[entry + 8:entry + 12], "big")
            data[offset + 4:offset + 10] = b"\xff" * 6  # script, feature, lookup list offsets
    damaged = tmp_path / "damaged.ttf"
    damaged.write_bytes(bytes(data))
    with pytest.raises(FontError, match=r"damaged\.ttf: cannot read its kerning"):
        Font.from_truetype(damaged, PIXELS)


@pytest.mark.skipif(not DEJAVU.exists(), reason=f"{DEJAVU} is not installed (fonts-dejavu-core)")
def test_a_real_font_with_gpos_kerning() -> None:
    font = Font.from_truetype(DEJAVU, 24)
    assert len(font.codes) == 95
    assert font.kerning[(ord("A"), ord("V"))] < -1  # DejaVu Sans kerns A V by about 1.5 pixels
    assert 20 < font.line_height < 32 and font.ascent > font.descent > 0
