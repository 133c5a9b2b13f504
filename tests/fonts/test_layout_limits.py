"""Layout at its edges: an exact fit, a million characters wrapped in linear time, and values
no layout can use (an unknown align, a non-finite or huge spacing or scale, a lone surrogate)
refused with a line naming the field, when set, not frames later in the renderer."""

from __future__ import annotations

import re
import time

import numpy as np
import pytest
from sinewy.fonts import Font, GlyphImage, Text
from sinewy.fonts.layout import layout

EXACT = Font("exact", [GlyphImage(ord("A"), np.full((4, 7), 255, np.uint8), 0, 4, 7.0),
                       GlyphImage(ord(" "), np.zeros((0, 0), np.uint8), 0, 0, 3.0)],
             ascent=4, descent=1, line_height=6)


def test_a_line_that_fits_the_width_exactly_is_one_line() -> None:
    """"AA" ends at 7 + 7 = 14: it fits width 14 (not past it), and not 13.99."""
    assert layout(EXACT, "AA", width=14).lines[0] == 1
    assert layout(EXACT, "AA", width=13.99).lines[0] == 2
    assert layout(EXACT, "AA A", width=14).lines[0] == 2
    assert layout(EXACT, "A AA", width=17).lines[0] == 2  # 7 + 3 + 7 = 17 fits, the 3rd not


def test_wrapping_a_million_characters_is_linear() -> None:
    words = ("AAAA " * 200_000)[:1_000_000]
    start = time.process_time()
    placed = layout(Font.default(), words, width=200)
    seconds = time.process_time() - start
    assert seconds < 20  # quadratic, it took minutes
    per_line = int(np.count_nonzero(placed.y == placed.y[0]))
    assert placed.lines[0] == -(-len(words) // per_line)
    tenth = layout(Font.default(), words[:100_000], width=200)
    assert tenth.lines[0] == -(-100_000 // per_line)


@pytest.mark.parametrize("options, message", [
    ({"align": "justify"}, "align 'justify': expected one of left, center, right"),
    ({"anchor": "up"}, "anchor 'up': expected one of baseline, top, middle, bottom"),
    ({"line_spacing": 1e308}, "line_spacing 1e+308: expected a finite number in"),
    ({"line_spacing": float("nan")}, "line_spacing nan: expected a finite number in"),
    ({"width": float("inf")}, "width inf: expected a finite number > 0"),
])
def test_layout_refuses_values_it_cannot_lay_out(options, message: str) -> None:
    with pytest.raises(ValueError, match=f"^{re.escape(message)}"):
        layout(EXACT, "AA", **options)


@pytest.mark.parametrize("field, value", [("line_spacing", 1e308), ("scale", 1e38),
                                          ("scale", float("inf")), ("line_spacing", 0.0)])
def test_text_refuses_spacing_and_scale_out_of_bounds(field: str, value: float) -> None:
    text = Text("AA")
    with pytest.raises(ValueError, match=rf"^Text\.{field} = {re.escape(repr(value))}: "
                                         r"expected a finite number in \(0, "):
        setattr(text, field, value)


def test_a_lone_surrogate_is_refused_when_set() -> None:
    text = Text("ok")
    with pytest.raises(ValueError, match=r"^Text\.text = 'a\\ud800b': a lone surrogate "
                                         r"U\+D800 at index 1"):
        text.text = "a\ud800b"
    with pytest.raises(ValueError, match="lone surrogate"):
        Text("\udfff")
    with pytest.raises(ValueError, match="lone surrogate"):
        layout(EXACT, "A\ud800")
    assert text.text == "ok"
