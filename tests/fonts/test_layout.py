"""Layout against a plain reference written here character by character (pen, kerning, greedy
word wrap, alignment, anchors), over texts hypothesis makes up."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sinewy.fonts import Font, GlyphImage
from sinewy.fonts.layout import layout, layout_many

ADVANCES = {"A": 7, "V": 6, "T": 5, "o": 4.5, "i": 2, " ": 3, "?": 5, "W": 9}
KERNING = {("A", "V"): -1.5, ("T", "o"): -2, ("V", "A"): -1, ("o", " "): 0.5}
ASCENT, DESCENT, LINE = 8, 3, 12


def make_font() -> Font:
    glyphs = [GlyphImage(ord(c), np.full((4, 3), 255 * (c != " "), np.uint8), 0, 4, adv)
              for c, adv in ADVANCES.items()]
    return Font("layout-test", glyphs, ascent=ASCENT, descent=DESCENT, line_height=LINE,
                kerning={(ord(a), ord(b)): k for (a, b), k in KERNING.items()})


FONT = make_font()


def advance(c: str) -> float:
    return ADVANCES.get(c, ADVANCES["?"])  # a character the font lacks is drawn as "?"


def kern(a: str, b: str) -> float:
    known = (a if a in ADVANCES else "?", b if b in ADVANCES else "?")
    return KERNING.get(known, 0.0)


def reference_lines(text: str, width: float | None) -> list[str]:
    """Split into lines: at each newline, and (with a width) before the first inked character
    that passes the width, after the last space before it on the line when there is one; the
    spaces at a break stay on the line before."""
    lines = []
    for paragraph in text.split("\n"):
        start = 0
        while True:
            x, cut = 0.0, None
            for i in range(start, len(paragraph)):
                c = paragraph[i]
                if width is not None and c != " " and x + advance(c) > width:
                    spaces = [j for j in range(start + 1, i) if paragraph[j] == " "]
                    cut = spaces[-1] + 1 if spaces else max(i, start + 1)
                    while cut < len(paragraph) and paragraph[cut] == " ":
                        cut += 1  # the spaces at a break end the line before
                    break
                x += advance(c) + (kern(c, paragraph[i + 1]) if i + 1 < len(paragraph) else 0)
            if cut is None or cut >= len(paragraph):
                lines.append(paragraph[start:])
                break
            lines.append(paragraph[start:cut])
            start = cut
    return lines


def reference(text: str, width: float | None, align: str, anchor: str, spacing: float):
    """(char, x, y) of every inked character, the line count, width and height."""
    lines = reference_lines(text, width)
    step = LINE * spacing
    below = (len(lines) - 1) * step + DESCENT
    y0 = {"baseline": 0, "top": -ASCENT, "bottom": below, "middle": (below - ASCENT) / 2}[anchor]
    placed, widest = [], 0.0
    for number, line in enumerate(lines):
        x, row, line_width = 0.0, [], 0.0
        for i, c in enumerate(line):
            if c != " ":
                row.append((c, x))
                line_width = max(line_width, x + advance(c))
            x += advance(c) + (kern(c, line[i + 1]) if i + 1 < len(line) else 0)
        shift = {"left": 0, "center": line_width / 2, "right": line_width}[align]
        placed += [(c, x - shift, y0 - number * step) for c, x in row]
        widest = max(widest, line_width)
    return placed, len(lines), widest, below + ASCENT


def check(text: str, width=None, align="left", anchor="baseline", spacing=1.0) -> None:
    got = layout(FONT, text, width=width, align=align, anchor=anchor, line_spacing=spacing)
    placed, lines, widest, height = reference(text, width, align, anchor, spacing)
    chars = [chr(c) for c in FONT.codes[got.index[got.visible]]]
    assert chars == [c if c in ADVANCES else "?" for c, _, _ in placed]
    np.testing.assert_allclose(got.x[got.visible], [x for _, x, _ in placed], atol=1e-4)
    np.testing.assert_allclose(got.y[got.visible], [y for *_, y in placed], atol=1e-4)
    got_block = (got.lines[0], got.width[0], got.height[0])
    assert got_block == pytest.approx((lines, widest, height), abs=1e-4)


def test_kerning_moves_the_pen() -> None:
    got = layout(FONT, "AVA To")
    assert got.x.tolist() == [0, 7 - 1.5, 7 - 1.5 + 6 - 1, 7 - 1.5 + 6 - 1 + 7,
                              7 - 1.5 + 6 - 1 + 7 + 3, 7 - 1.5 + 6 - 1 + 7 + 3 + 5 - 2]
    assert got.visible.tolist() == [True, True, True, False, True, True]


def test_wrapping_breaks_at_spaces_and_inside_long_words() -> None:
    assert reference_lines("AA AA AA", 20) == ["AA ", "AA ", "AA"]
    assert reference_lines("WWWWW", 20) == ["WW", "WW", "W"]
    assert reference_lines("W W", 1) == ["W ", "W"]
    for text, width in [("AA AA AA", 20), ("WWWWW", 20), ("W W", 1), ("i  iii   W", 9)]:
        check(text, width)


@pytest.mark.parametrize("anchor", ["baseline", "top", "middle", "bottom"])
@pytest.mark.parametrize("align", ["left", "center", "right"])
def test_alignment_and_anchors(align: str, anchor: str) -> None:
    check("AV To\nW\n\ni ? Vo", None, align, anchor, 1.25)
    check("AV To W i ? Vo AAA", 25, align, anchor, 0.5)


def test_measure_gives_the_block_size() -> None:
    _, lines, widest, height = reference("AV To\nW", None, "left", "baseline", 1.5)
    assert FONT.measure("AV To\nW", line_spacing=1.5) == (widest, height)
    assert lines == 2 and height == LINE * 1.5 + ASCENT + DESCENT


def test_empty_and_blank_texts() -> None:
    for text in ("", "\n", "   ", " \n "):
        got = layout(FONT, text, anchor="top")
        assert not got.visible.any() and got.width[0] == 0
        assert got.lines[0] == text.count("\n") + 1


@settings(max_examples=300, deadline=None)
@given(
    text=st.text(alphabet="AVToiW? \né", max_size=60),
    width=st.none() | st.floats(1, 60),
    align=st.sampled_from(["left", "center", "right"]),
    anchor=st.sampled_from(["baseline", "top", "middle", "bottom"]),
    spacing=st.floats(0.5, 2.0),
)
def test_layout_matches_the_reference(text, width, align, anchor, spacing) -> None:
    check(text, width, align, anchor, spacing)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(
    st.text(alphabet="AVToiW? \n", max_size=25), st.none() | st.floats(1, 40),
    st.floats(0.5, 2.0), st.sampled_from(["left", "center", "right"]),
    st.sampled_from(["baseline", "top", "middle", "bottom"]),
), max_size=6))
def test_many_texts_at_once_match_each_alone(texts) -> None:
    together = layout_many(FONT, *map(list, zip(*texts, strict=True))) if texts else None
    start = 0
    for t, (text, width, spacing, align, anchor) in enumerate(texts):
        alone = layout(FONT, text, width=width, align=align, anchor=anchor, line_spacing=spacing)
        span = slice(start, start + len(text))
        start += len(text)
        assert np.array_equal(together.text[span], np.full(len(text), t))
        for field in ("x", "y", "index", "visible"):
            np.testing.assert_array_equal(getattr(together, field)[span], getattr(alone, field))
        for field in ("lines", "width", "height"):
            assert getattr(together, field)[t] == getattr(alone, field)[0], field
