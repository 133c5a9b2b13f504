"""Fonts as glyph atlases: every glyph of a font at one pixel size in one texture cut into a
grid of equal cells, so that render's instanced sprite path draws a whole text in one call.

Each cell holds its glyph at the same place relative to the pen origin (``origin``: the pen
point measured from the cell's bottom-left, on the baseline), with a transparent border of
``PADDING`` pixels, so a glyph is drawn by placing its whole cell at ``pen - origin``.

A font loaded from a file in a watching App (``sinewy run --watch``) is loaded again when the
file changes: the same ``Font`` takes the new atlas and metrics (its ``generation`` counts the
reloads), and the texts in it are laid out again.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np
from sinewy.core.app import App, resolve_path
from sinewy.core.errors import SinewyError
from sinewy.core.watch import watch_file
from sinewy.render.material import Texture
from sinewy.render.sprites import SpriteSheet

PADDING = 1  # transparent pixels around each glyph in its cell
MAX_ATLAS = 16384  # pixels a side: what every OpenGL 4.3 driver takes as a texture
PRINTABLE_ASCII = "".join(map(chr, range(32, 127)))
NEWLINE = 10


class FontError(SinewyError, ValueError):
    """A font file that cannot be read or makes no usable atlas; the message names the file."""


@dataclass(frozen=True, eq=False)
class GlyphImage:
    """One glyph to put in an atlas: its ``pixels`` (``(h, w)`` uint8 coverage, drawn white, or
    ``(h, w, 4)`` uint8 RGBA as it is), the pen-to-left-edge ``left`` and baseline-to-top-edge
    ``top`` offsets (pixels, y up) and the ``advance`` of the pen (pixels)."""

    code: int
    pixels: np.ndarray
    left: int = 0
    top: int = 0
    advance: float = 0.0


class Font:
    """A glyph atlas with metrics (pixels): ``ascent`` above and ``descent`` below the baseline,
    ``line_height`` from one baseline to the next, per glyph ``advance`` and ``ink`` (whether it
    draws anything), and kerning pairs ``{(first, second): pixels}`` keyed by character code.

    Characters the font lacks are drawn as ``replacement`` (``?`` where the font has it).
    ``filter``: ``"nearest"`` (crisp pixels, the default) or ``"linear"`` (smoother when scaled).
    """

    def __init__(
        self,
        name: str,
        glyphs: Sequence[GlyphImage],
        *,
        ascent: float,
        descent: float,
        line_height: float,
        kerning: Mapping[tuple[int, int], float] | None = None,
        filter: str = "nearest",
        replacement: str = "?",
    ) -> None:
        self.name = name
        if not glyphs:
            raise FontError(f"{name}: no glyphs to make an atlas of")
        glyphs = sorted((_checked(name, g) for g in glyphs), key=lambda g: g.code)
        codes = np.array([g.code for g in glyphs], np.int64)
        if len(np.unique(codes)) != len(codes):
            repeated = codes[1:][codes[1:] == codes[:-1]]
            raise FontError(f"{name}: character {int(repeated[0])} is given twice")
        metrics = {"ascent": ascent, "descent": descent, "line_height": line_height}
        for field, value in metrics.items():
            if not (math.isfinite(value) and value >= 0):
                raise FontError(f"{name}: {field} {value!r}, expected a finite number >= 0")
        self.codes = codes
        self.ascent = float(ascent)
        self.descent = float(descent)
        self.line_height = float(line_height)
        self.advance = np.array([g.advance for g in glyphs], np.float32)
        if not np.all(np.isfinite(self.advance)):
            bad = glyphs[int(np.flatnonzero(~np.isfinite(self.advance))[0])]
            raise FontError(f"{name}: character {bad.code} has advance {bad.advance!r}")
        self.ink = np.array([_coverage(g).any() for g in glyphs], bool)
        self._pack(glyphs, filter)
        self._set_kerning(kerning or {})
        wanted = np.flatnonzero(self.codes == ord(replacement))
        self.replacement = int(wanted[0]) if len(wanted) else 0  # glyph index
        self.generation = 0  # reloads of its file (a new atlas each)

    def _watch(self, path: str | Path, load: Callable[[Path], Font]) -> Font:
        """This font (just loaded from ``path``), made again by ``load(path)`` when its file
        changes in a watching App."""

        def reload(path: Path) -> None:
            fresh, generation = load(path), self.generation + 1
            vars(self).update(vars(fresh))
            self.generation = generation

        watch_file(App.current(), resolve_path(path, what="font"), reload, what="font")
        return self

    def _pack(self, glyphs: Sequence[GlyphImage], filter: str) -> None:
        """Place each glyph in its cell of a near-square grid; glyph ``i`` is frame ``i``."""
        inked = [g for g, ink in zip(glyphs, self.ink, strict=True) if ink] or list(glyphs[:1])
        left = min(g.left for g in inked)
        right = max(g.left + g.pixels.shape[1] for g in inked)
        bottom = min(g.top - g.pixels.shape[0] for g in inked)
        top = max(g.top for g in inked)
        self.cell = (right - left + 2 * PADDING, top - bottom + 2 * PADDING)
        self.origin = (PADDING - left, PADDING - bottom)
        width, height = self.cell
        columns = math.ceil(math.sqrt(len(glyphs)))
        rows = math.ceil(len(glyphs) / columns)
        if columns * width > MAX_ATLAS or rows * height > MAX_ATLAS:
            raise FontError(
                f"{self.name}: {len(glyphs)} glyphs of {width}x{height} pixels need an atlas of "
                f"{columns * width}x{rows * height}, more than {MAX_ATLAS} a side: use a smaller "
                "size or fewer characters"
            )
        pixels = np.zeros((rows * height, columns * width, 4), np.uint8)
        pixels[..., :3] = 255  # transparent white: no dark fringe where linear filtering blends
        for index, glyph in enumerate(glyphs):
            if not self.ink[index]:
                continue  # draws nothing (and may not fit the cell, which the ink sets)
            row, column = divmod(index, columns)
            h, w = glyph.pixels.shape[:2]
            x = column * width + self.origin[0] + glyph.left
            y = row * height + height - self.origin[1] - glyph.top  # image rows go down
            block = pixels[y : y + h, x : x + w]
            if glyph.pixels.ndim == 3:
                block[:] = glyph.pixels
            else:
                block[..., 3] = glyph.pixels
        self.texture = Texture(pixels, filter=filter, name=f"font atlas {self.name}")
        self.sheet = SpriteSheet(self.texture, columns, rows)

    def _set_kerning(self, kerning: Mapping[tuple[int, int], float]) -> None:
        pairs = [(self.codes.searchsorted(a), self.codes.searchsorted(b), v)
                 for (a, b), v in kerning.items() if v and a in self and b in self]
        keys = np.array([a * len(self.codes) + b for a, b, _ in pairs], np.int64)
        order = np.argsort(keys)
        self._kern_keys = keys[order]
        self._kern_values = np.array([v for *_, v in pairs], np.float32).reshape(-1)[order]

    def __contains__(self, code: object) -> bool:
        if not isinstance(code, int | np.integer):
            return False
        position = int(self.codes.searchsorted(code))
        return position < len(self.codes) and self.codes[position] == code

    def __repr__(self) -> str:
        return f"Font({self.name!r}, {len(self.codes)} glyphs, cell {self.cell})"

    @property
    def kerning(self) -> dict[tuple[int, int], float]:
        """The kerning pairs in pixels, keyed by (first, second) character code."""
        n = len(self.codes)
        return {(int(self.codes[k // n]), int(self.codes[k % n])): float(v)
                for k, v in zip(self._kern_keys, self._kern_values, strict=True)}

    def index(self, codes: np.ndarray) -> np.ndarray:
        """The glyph index of each character code (``replacement`` for those the font lacks)."""
        found = np.minimum(self.codes.searchsorted(codes), len(self.codes) - 1)
        return np.where(self.codes[found] == codes, found, self.replacement)

    def pair_kerning(self, first: np.ndarray, second: np.ndarray) -> np.ndarray | None:
        """Kerning in pixels between glyph indices ``first[i]`` and ``second[i]`` (None when the
        font has no pairs)."""
        if not len(self._kern_keys):
            return None
        keys = first * len(self.codes) + second
        found = np.minimum(self._kern_keys.searchsorted(keys), len(self._kern_keys) - 1)
        return np.where(self._kern_keys[found] == keys, self._kern_values[found], np.float32(0))

    def measure(self, text: str, **options: object) -> tuple[float, float]:
        """(width, height) in pixels of ``text`` laid out with ``layout`` options."""
        from sinewy.fonts.layout import layout

        placed = layout(self, text, **options)  # type: ignore[arg-type]
        return float(placed.width[0]), float(placed.height[0])

    @classmethod
    def default(cls) -> Font:
        """The built-in pixel font (``sinewy.fonts.pixelfont``), made once per process."""
        return default_font()

    @classmethod
    def from_truetype(
        cls, path: str | Path, size: int, *, chars: Iterable[str] = PRINTABLE_ASCII,
        antialias: bool = True, filter: str = "nearest", face: int = 0,
    ) -> Font:
        """Rasterise a TrueType/OpenType/WOFF font at ``size`` pixels per em (FreeType), with
        its kerning (the GPOS ``kern`` feature, else the legacy ``kern`` table); ``face``
        picks the font of a collection (``.ttc``). A relative path is in the game's folder."""
        from sinewy.fonts.truetype import load_truetype

        chars = "".join(chars)
        return load_truetype(path, size, chars=chars, antialias=antialias, filter=filter,
                             face=face)._watch(path, lambda path: load_truetype(
                                 path, size, chars=chars, antialias=antialias, filter=filter,
                                 face=face))

    @classmethod
    def from_bmfont(cls, path: str | Path, *, filter: str = "nearest") -> Font:
        """Load an AngelCode BMFont (text, XML or binary ``.fnt``) and its page images; a
        relative path is in the game's folder."""
        from sinewy.fonts.bmfont import load_bmfont

        return load_bmfont(path, filter=filter)._watch(
            path, lambda path: load_bmfont(path, filter=filter))


def load_font(path: str | Path, size: int | None = None, **options: object) -> Font:
    """A font from a file: a BMFont ``.fnt`` (``size`` must be None), else a TrueType/OpenType
    font rasterised at ``size`` pixels."""
    if Path(path).suffix.lower() == ".fnt":
        if size is not None:
            raise FontError(f"{path}: a BMFont has its own pixel size; do not pass size={size}")
        return Font.from_bmfont(path, **options)  # type: ignore[arg-type]
    if size is None:
        raise FontError(f"{path}: give the pixel size to rasterise a TrueType/OpenType font at")
    return Font.from_truetype(path, size, **options)  # type: ignore[arg-type]


def _checked(name: str, glyph: GlyphImage) -> GlyphImage:
    pixels = glyph.pixels
    shape = np.shape(pixels)
    if not (isinstance(pixels, np.ndarray) and pixels.dtype == np.uint8 and (
        len(shape) == 2 or (len(shape) == 3 and shape[2] == 4)
    )):
        raise FontError(
            f"{name}: character {glyph.code} has pixels of shape {np.shape(pixels)}, expected "
            "(h, w) or (h, w, 4) uint8"
        )
    if not 0 <= glyph.code <= 0x10FFFF or glyph.code == NEWLINE:
        raise FontError(f"{name}: character code {glyph.code} cannot be a glyph")
    return glyph


def _coverage(glyph: GlyphImage) -> np.ndarray:
    pixels = glyph.pixels
    return pixels[..., 3] if pixels.ndim == 3 else pixels


@cache
def default_font() -> Font:
    """The built-in 5x7 pixel font."""
    from sinewy.fonts import pixelfont

    glyphs = []
    for char, drawing in pixelfont.GLYPHS.items():
        rows = drawing.split()
        pixels = np.array([[255 if bit == "#" else 0 for bit in row] for row in rows], np.uint8)
        glyphs.append(GlyphImage(ord(char), pixels, 0, pixelfont.ASCENT, pixelfont.ADVANCE))
    return Font(
        pixelfont.NAME, glyphs, ascent=pixelfont.ASCENT, descent=pixelfont.DESCENT,
        line_height=pixelfont.LINE_HEIGHT,
    )
