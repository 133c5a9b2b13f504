"""Text layout as array work: the pen origin of every character, in font pixels, relative to the
anchor point (y up), with kerning, hard line breaks (``\\n``), greedy word wrapping at a width,
line spacing, horizontal alignment of each line and a vertical anchor of the block.

One pass of numpy over the characters; only wrapping loops, once per line it breaks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from sinewy.fonts.atlas import Font

ALIGN = {"left": 0.0, "center": 0.5, "right": 1.0}
ANCHORS = ("baseline", "top", "middle", "bottom")
_SPACE, _NEWLINE = 32, 10


@dataclass(eq=False)
class Layout:
    """Where each character of a text goes: ``x``, ``y`` its pen origin (font pixels from the
    anchor, y up), ``index`` its glyph, ``visible`` whether it draws; the block's ``lines``,
    ``width`` (the widest line's ink) and ``height`` (first line's ascent to last line's
    descent)."""

    codes: np.ndarray
    x: np.ndarray
    y: np.ndarray
    index: np.ndarray
    visible: np.ndarray
    lines: int
    width: float
    height: float


def text_codes(text: str) -> np.ndarray:
    """The character codes of ``text``, uint32."""
    return np.frombuffer(text.encode("utf-32-le"), np.uint32)


def layout(
    font: Font,
    text: str,
    *,
    width: float | None = None,
    line_spacing: float = 1.0,
    align: str = "left",
    anchor: str = "baseline",
) -> Layout:
    """Lay ``text`` out in ``font``; ``width`` (font pixels) wraps lines at spaces (a word wider
    than it breaks between characters)."""
    codes = text_codes(text)
    n = len(codes)
    newline = codes == _NEWLINE
    index = font.index(codes)
    advance = font.advance[index]
    advance[newline] = 0
    visible = font.ink[index] & ~newline
    step = advance.copy()
    kerning = font.pair_kerning(index[:-1], index[1:]) if n > 1 else None
    if kerning is not None:
        step[:-1] += kerning
    pen = np.cumsum(step, dtype=np.float64)
    pen -= step  # the pen before each character
    starts = np.zeros(n, bool)
    starts[:1] = True
    starts[1:] = newline[:-1]
    if width is not None:
        _wrap(starts, pen, advance, visible, codes == _SPACE, newline, float(width))
    first = np.flatnonzero(starts)
    line = np.cumsum(starts) - 1
    x = pen - pen[first][line] if n else pen
    widths = (
        np.maximum.reduceat(np.where(visible, x + advance, 0.0), first) if n else np.zeros(1)
    )
    lines = len(first) + int(n == 0 or newline[-1])  # a final newline starts an empty line
    x -= ALIGN[align] * widths[line]
    spacing = font.line_height * line_spacing
    below = (lines - 1) * spacing + font.descent  # the last baseline's descent, from line 0
    baseline = {"baseline": 0.0, "top": -font.ascent, "bottom": below,
                "middle": (below - font.ascent) / 2}[anchor]
    y = baseline - spacing * line
    return Layout(codes, x.astype(np.float32), y.astype(np.float32), index, visible, lines,
                  float(widths.max()), float(below + font.ascent))


def _wrap(
    starts: np.ndarray, pen: np.ndarray, advance: np.ndarray, visible: np.ndarray,
    space: np.ndarray, newline: np.ndarray, width: float,
) -> None:
    """Mark in ``starts`` where greedy wrapping at ``width`` begins new lines: after the last
    space before the first character whose ink passes the width, else before that character;
    the spaces at a break end the line before."""
    n, begin = len(starts), 0
    hard = np.flatnonzero(starts)
    blank = space | newline
    while begin < n:
        end = int(hard[hard.searchsorted(begin, "right")]) if begin < hard[-1] else n
        over = np.flatnonzero(visible[begin:end] & (pen[begin:end] - pen[begin]
                                                    + advance[begin:end] > width))
        if not len(over):
            begin = end
            continue
        k = begin + int(over[0])
        gaps = np.flatnonzero(space[begin + 1 : k])
        new = begin + 2 + int(gaps[-1]) if len(gaps) else max(k, begin + 1)
        inked = np.flatnonzero(~blank[new:end])  # spaces at a break stay on the line before
        new = new + int(inked[0]) if len(inked) else end
        if new < end:
            starts[new] = True
        begin = min(new, end)
