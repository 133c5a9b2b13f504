"""Hostile TrueType/OpenType/WOFF files (font_bombs): a huge glyph, kerning that decompiles to
billions of records, a WOFF that inflates a thousandfold. Each is one line naming the file,
found in bounded time and memory, before FreeType or fontTools does the work."""

from __future__ import annotations

import time
from pathlib import Path

import font_bombs
import pytest
from sinewy.fonts import Font, FontError
from sinewy.fonts.truetype import MAX_FONT_BYTES


def timed(call):
    start = time.process_time()
    try:
        return call(), time.process_time() - start
    except FontError as error:
        return error, time.process_time() - start


def test_a_glyph_far_larger_than_its_em_is_refused_from_its_metrics(tmp_path: Path) -> None:
    """16 units per em and a square of 16000: 16000 x 16000 pixels at size 16."""
    path = font_bombs.font(tmp_path / "huge.ttf", upem=16, side=16000)
    error, seconds = timed(lambda: Font.from_truetype(path, 16))
    assert isinstance(error, FontError), error
    assert str(error).startswith(f"{path}: character 65 (U+0041) is 16000x16000 pixels")
    assert seconds < 2


def test_a_small_glyph_drawn_far_from_its_pen_is_refused(tmp_path: Path) -> None:
    """B a 16 x 16 square 94 em off its pen: small to render, but every glyph's cell (the atlas
    holds them in cells of one size, placed from the pen) would be 1500 pixels a side, a
    276 MB atlas for 26 letters."""
    path = font_bombs.font(tmp_path / "far.ttf", upem=16, side=16, at=1500)
    error, seconds = timed(lambda: Font.from_truetype(path, 16))
    assert isinstance(error, FontError), error
    assert str(error).startswith(f"{path}: character 66 (U+0042) is drawn 1500, 1516 pixels")
    assert "from its pen" in str(error) and seconds < 2


def test_a_glyph_of_normal_size_still_renders(tmp_path: Path) -> None:
    path = font_bombs.font(tmp_path / "ok.ttf", upem=16, side=16)
    font = Font.from_truetype(path, 16)
    assert len(font.codes) == 26 and font.cell[0] >= 16


@pytest.mark.timeout(60)
@pytest.mark.parametrize("subtable", ["shared_pair_sets", "empty_class_records"])
def test_kerning_bombs_are_bounded(tmp_path: Path, subtable: str) -> None:
    table = font_bombs.gpos(getattr(font_bombs, subtable)())
    path = font_bombs.font(tmp_path / f"{subtable}.ttf", gpos=table)
    assert path.stat().st_size < 250_000
    result, seconds = timed(lambda: Font.from_truetype(path, 16))
    assert seconds < 5
    if isinstance(result, FontError):
        assert str(result).startswith(f"{path}: ")
    else:  # every A-Z pair is kerned by the shared set: -10 units at 16/1000
        assert result.kerning == {} if subtable == "empty_class_records" else (
            result.kerning[(65, 66)] == pytest.approx(-0.16))


def test_the_kerning_parser_agrees_with_fonttools_on_small_tables(tmp_path: Path) -> None:
    """The shared-set table, small enough for fontTools: the same pairs."""
    from fontTools.ttLib import TTFont
    from sinewy.fonts.truetype import font_kerning

    path = font_bombs.font(tmp_path / "small.ttf",
                           gpos=font_bombs.gpos(font_bombs.shared_pair_sets(2, 2)))
    glyph_of = {code: 1 for code in range(65, 91)}
    ours = font_kerning(path, path.read_bytes(), glyph_of)
    table = TTFont(str(path))["GPOS"].table
    subtable = table.LookupList.Lookup[0].SubTable[0]
    order = TTFont(str(path)).getGlyphOrder()
    wanted = {order.index(name) for name in subtable.Coverage.glyphs if name == "square"}
    expected = {}
    for first, pair_set in zip(subtable.Coverage.glyphs, subtable.PairSet, strict=True):
        if order.index(first) in wanted:
            for record in pair_set.PairValueRecord:
                if record.SecondGlyph == "square":
                    expected = {(a, b): record.Value1.XAdvance for a in glyph_of for b in glyph_of}
    assert ours == expected and expected


def test_a_woff_that_inflates_past_the_bound_is_refused_before_freetype(tmp_path: Path) -> None:
    path = font_bombs.woff_bomb(tmp_path / "bomb.woff", MAX_FONT_BYTES + (1 << 20))
    assert path.stat().st_size < 200_000
    error, seconds = timed(lambda: Font.from_truetype(path, 16))
    assert isinstance(error, FontError), error
    assert str(error).startswith(f"{path}: a WOFF font that decompresses to ")
    assert seconds < 1


def test_a_font_file_over_the_bound_is_refused_from_its_size(tmp_path: Path) -> None:
    path = tmp_path / "big.ttf"
    with open(path, "wb") as file:
        file.truncate(MAX_FONT_BYTES + 1)
    with pytest.raises(FontError, match=r"big\.ttf: .* bytes, more than"):
        Font.from_truetype(path, 16)


def test_a_collection_takes_a_face_index(tmp_path: Path) -> None:
    from fontTools.ttLib import TTFont
    from fontTools.ttLib.ttCollection import TTCollection

    collection = TTCollection()
    collection.fonts = [TTFont(str(font_bombs.font(tmp_path / f"{side}.ttf", side=side)))
                        for side in (500, 1000)]
    path = tmp_path / "both.ttc"
    collection.save(str(path))
    small, large = (Font.from_truetype(path, 16, face=face) for face in (0, 1))
    assert small.cell[0] < large.cell[0]  # 8 and 16 pixel squares
    assert large.kerning == small.kerning == {}
    with pytest.raises(FontError, match=r"both\.ttc: .*no face 2"):
        Font.from_truetype(path, 16, face=2)


def test_font_paths_resolve_through_the_game_folder(tmp_path: Path, monkeypatch) -> None:
    from sinewy.core.app import App

    game = tmp_path / "game"
    (game / "fonts").mkdir(parents=True)
    font_bombs.font(game / "fonts" / "ok.ttf")
    monkeypatch.chdir(tmp_path)  # not the game's folder
    app = App(game_dir=game, discover=False)
    with app.use_world():
        assert len(Font.from_truetype("fonts/ok.ttf", 16).codes) == 26
        with pytest.raises(FontError, match=rf"cannot read the font file .*looked for "
                                            rf"{game}/fonts/gone\.ttf"):
            Font.from_truetype("fonts/gone.ttf", 16)
