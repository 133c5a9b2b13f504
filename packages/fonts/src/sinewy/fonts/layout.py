"""Text layout as array work: the pen origin of every character, in font pixels, relative to its
text's anchor point (y up), with kerning, hard line breaks (``\\n``), greedy word wrapping at a
width, line spacing, horizontal alignment of each line and a vertical anchor of each block.

``layout_many`` lays out many texts of one font in one pass of numpy over all their characters
(what the text system does each frame); only wrapping loops, once per line it breaks.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from sinewy.fonts.atlas import Font

ALIGN = {"left": 0.0, "center": 0.5, "right": 1.0}
ANCHORS = ("baseline", "top", "middle", "bottom")
MAX_LINE_SPACING = 1000.0  # line heights from one baseline to the next
_SPACE, _NEWLINE = 32, 10


@dataclass(eq=False)
class Layout:
    """Where each character goes: ``x``, ``y`` its pen origin (font pixels from its text's
    anchor, y up), ``index`` its glyph, ``visible`` whether it draws, ``text`` which text it is
    in (characters in text order, text after text); per text its ``lines``, ``width`` (the
    widest line's advances) and ``height`` (first line's ascent to last line's descent)."""

    codes: np.ndarray
    x: np.ndarray
    y: np.ndarray
    index: np.ndarray
    visible: np.ndarray
    text: np.ndarray
    lines: np.ndarray
    width: np.ndarray
    height: np.ndarray


def text_codes(text: str) -> np.ndarray:
    """The character codes of ``text``, uint32 (``ValueError`` for a lone surrogate)."""
    try:
        return np.frombuffer(text.encode("utf-32-le"), np.uint32)
    except UnicodeEncodeError as error:
        raise ValueError(surrogate_message(error)) from None


def surrogate_message(error: UnicodeEncodeError) -> str:
    """What is wrong with a text that holds a lone surrogate (no character: unencodable)."""
    return (f"a lone surrogate U+{ord(error.object[error.start]):04X} at index {error.start}: "
            "expected Unicode text")


def check_options(width: float | None, line_spacing: float, align: str, anchor: str) -> None:
    """Refuse layout options no layout can use, naming the option (``ValueError``)."""
    if align not in ALIGN:
        raise ValueError(f"align {align!r}: expected one of {', '.join(ALIGN)}")
    if anchor not in ANCHORS:
        raise ValueError(f"anchor {anchor!r}: expected one of {', '.join(ANCHORS)}")
    if not 0 < line_spacing <= MAX_LINE_SPACING:  # also refuses NaN
        raise ValueError(f"line_spacing {line_spacing!r}: expected a finite number in "
                         f"(0, {MAX_LINE_SPACING:g}]")
    if width is not None and not (0 < width < float("inf")):
        raise ValueError(f"width {width!r}: expected a finite number > 0, or None")


def layout(
    font: Font,
    text: str,
    *,
    width: float | None = None,
    line_spacing: float = 1.0,
    align: str = "left",
    anchor: str = "baseline",
) -> Layout:
    """Lay one ``text`` out in ``font``; ``width`` (font pixels) wraps lines at spaces (a word
    wider than it breaks between characters)."""
    return layout_many(font, [text], [width], [line_spacing], [align], [anchor])


def layout_many(
    font: Font,
    texts: Sequence[str],
    widths: Sequence[float | None],
    line_spacings: Sequence[float],
    aligns: Sequence[str],
    anchors: Sequence[str],
) -> Layout:
    """Lay many texts out at once, each with its own wrap width, spacing, align and anchor."""
    for options in set(zip(widths, line_spacings, aligns, anchors, strict=True)):
        check_options(*options)  # each distinct set of options once
    lengths = np.fromiter(map(len, texts), np.int64, len(texts))
    codes = text_codes("".join(texts))
    n, count = len(codes), len(texts)
    first_char = np.cumsum(lengths) - lengths
    text = np.repeat(np.arange(count), lengths)
    newline = codes == _NEWLINE
    index = font.index(codes)
    advance = font.advance[index]
    advance[newline] = 0
    visible = font.ink[index] & ~newline
    step = advance.copy()
    kerning = font.pair_kerning(index[:-1], index[1:]) if n > 1 else None
    if kerning is not None:
        step[:-1] += kerning  # across a text's end it only moves a line start: no effect
    pen = np.cumsum(step, dtype=np.float64)
    pen -= step  # the pen before each character
    starts = np.zeros(n + 1, bool)
    starts[1:] = newline
    starts[first_char] = True
    starts = starts[:n]
    for t, limit in enumerate(widths):
        if limit is not None and lengths[t]:
            span = slice(first_char[t], first_char[t] + lengths[t])
            _wrap(starts[span], pen[span], advance[span], visible[span], codes[span],
                  float(limit))
    first = np.flatnonzero(starts)
    line = np.cumsum(starts) - 1
    x = pen - pen[first][line] if n else pen
    line_width = np.maximum.reduceat(np.where(visible, x + advance, 0.0), first) if n else x
    started = np.concatenate([[0], np.cumsum(starts)])
    real = started[first_char + lengths] - started[first_char]  # lines with characters
    ends_blank = np.ones(count, bool)  # empty texts and texts ending in a newline
    ends_blank[lengths > 0] = newline[(first_char + lengths - 1)[lengths > 0]]
    line_count = real + ends_blank
    x -= np.array([ALIGN[a] for a in aligns])[text[first]][line] * line_width[line]
    spacing = font.line_height * np.asarray(line_spacings, np.float64)
    below = (line_count - 1) * spacing + font.descent  # last baseline's descent, from line 0
    kind = np.array([ANCHORS.index(a) for a in anchors])
    baseline = np.choose(kind, [np.zeros(count), np.full(count, -font.ascent), (
        below - font.ascent) / 2, below])
    first_line = np.cumsum(real) - real
    y = baseline[text] - spacing[text] * (line - first_line[text])
    widest = np.zeros(count)
    if n:
        widest[real > 0] = np.maximum.reduceat(line_width, first_line[real > 0])
    return Layout(codes, x.astype(np.float32), y.astype(np.float32), index, visible, text,
                  line_count, widest, below + font.ascent)


def _wrap(starts: np.ndarray, pen: np.ndarray, advance: np.ndarray, visible: np.ndarray,
          codes: np.ndarray, width: float) -> None:
    """Mark in ``starts`` (one text's) where greedy wrapping at ``width`` begins new lines:
    after the last space before the first character whose ink passes the width, else before
    that character; the spaces at a break end the line before. Linear: each search looks at
    a window that doubles until it finds what it looks for, so a line costs about its length."""
    n, begin = len(starts), 0
    space = codes == _SPACE
    blank = space | (codes == _NEWLINE)
    hard = np.flatnonzero(starts)
    while begin < n:
        end = int(hard[hard.searchsorted(begin, "right")]) if begin < hard[-1] else n
        k = _first(lambda a, b, o=pen[begin]: visible[a:b] & (pen[a:b] - o + advance[a:b] > width),
                   begin, end)
        if k == end:
            begin = end
            continue
        gaps = np.flatnonzero(space[begin + 1 : k])
        new = begin + 2 + int(gaps[-1]) if len(gaps) else max(k, begin + 1)
        new = _first(lambda a, b: ~blank[a:b], new, end)  # spaces at a break stay before
        if new < end:
            starts[new] = True
        begin = min(new, end)


def _first(test: Callable[[int, int], np.ndarray], start: int, end: int) -> int:
    """The first index in ``start..end`` where ``test(a, b)`` (a mask of ``a..b``) holds, else
    ``end``; windows of 64, 128, ... elements, so the work is about the distance found."""
    size = 64
    while start < end:
        stop = min(end, start + size)
        found = np.flatnonzero(test(start, stop))
        if len(found):
            return start + int(found[0])
        start, size = stop, 2 * size
    return end
