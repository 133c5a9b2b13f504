"""Text on screen: the ``Text`` component, its glyphs taken from a pool, drawn as render sprites.

A message is a list of ``Glyph`` objects, one per character, taken from the ``GlyphPool`` of its
font. Each pool owns one sprite batch of render's instanced sprite path (the font's atlas
texture with a shader of its own, so no other sprite shares it), in which glyph slot ``i`` is
row ``i``; a free glyph is a zero-size quad. Changing a text lays it out again into the rows of
the glyphs it has, taking more from the pool or giving some back only where its length changes:
no glyph object is made or dropped per frame once the pool has grown to the most text shown.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import esper
import numpy as np
from sinewy.core.store import Store
from sinewy.fonts.atlas import Font
from sinewy.fonts.layout import (
    ALIGN,
    ANCHORS,
    MAX_LINE_SPACING,
    layout_many,
    surrogate_message,
)
from sinewy.render.shader import Shader, sprite_shader
from sinewy.render.sprites import SpriteBatch, Sprites
from sinewy.render.transform import Transform, Transforms

MAX_SCALE = 1e6  # world units per font pixel
_GROWTH = 64  # glyph slots a pool grows by at least (its sprite table grows by doubling)


class Glyph:
    """One character of a message: a quad of its font's atlas, from the font's pool. Its
    ``position`` (the cell's centre) and ``color`` are those of the last layout; setting the
    colour tints this glyph until the text changes."""

    __slots__ = ("_pool", "slot")

    def __init__(self, pool: GlyphPool, slot: int) -> None:
        self._pool = pool
        self.slot = slot

    def __repr__(self) -> str:
        return f"Glyph({self.char!r}, slot {self.slot})"

    @property
    def char(self) -> str:
        """The character this glyph shows."""
        return chr(self._pool.codes[self.slot])

    @property
    def position(self) -> np.ndarray:
        """Centre of the glyph's cell in world units (a copy)."""
        return np.array(self._pool.table.position[self.slot])

    @property
    def color(self) -> np.ndarray:
        """RGBA multiplier (a copy)."""
        return np.array(self._pool.table.color[self.slot])

    @color.setter
    def color(self, value: Sequence[float]) -> None:
        self._pool.table.color[self.slot] = _color(value, "Glyph.color")


class GlyphPool:
    """The glyphs of one font in one App: their objects by slot, the free slots, and the sprite
    batch whose row ``i`` draws slot ``i``."""

    def __init__(self, font: Font, sprites: Sprites, shader: Shader) -> None:
        self.font = font
        self.generation = font.generation  # the atlas its batch draws from
        self.sprites = sprites
        self.shader = shader
        self.glyphs: list[Glyph] = []
        self.codes = np.zeros(0, np.uint32)
        self._free: list[int] = []  # a stack of free slots
        self.batch: SpriteBatch | None = None

    def __len__(self) -> int:
        """Glyphs in use."""
        return len(self.glyphs) - len(self._free)

    @property
    def table(self) -> Any:
        """The sprite batch's columns (row ``i`` is slot ``i``)."""
        assert self.batch is not None
        return self.batch.table

    def release_unused(self) -> None:
        """Drop the batch's rows while no glyph is in use: render then drops the empty batch
        and frees the atlas texture; taking a glyph again makes them anew."""
        if self.batch is not None and not len(self):
            self.batch.table.clear()
            self.batch = None

    def take(self, count: int) -> list[int]:
        """``count`` free slots (growing the pool when it has too few)."""
        if self.batch is None and self.glyphs:
            self.batch = self.sprites.batch(self.font.sheet, self.shader)
            self._add_rows(0, len(self.glyphs))
        if len(self._free) < count:
            self._grow(count - len(self._free))
        taken = self._free[len(self._free) - count :]
        del self._free[len(self._free) - count :]
        taken.reverse()  # the stack's top first
        return taken

    def give(self, slots: np.ndarray) -> None:
        """Take back glyph ``slots`` (they draw nothing until taken again)."""
        if len(slots):
            self.table.scale[slots] = 0
            self._free.extend(slots.tolist())

    def _grow(self, needed: int) -> None:
        old = len(self.glyphs)
        new = old + max(needed, _GROWTH)  # not doubling: every row is drawn, free or not
        self.glyphs.extend(Glyph(self, slot) for slot in range(old, new))
        self.codes = np.concatenate([self.codes, np.zeros(new - old, np.uint32)])
        self._free[:0] = range(new - 1, old - 1, -1)  # below the free ones: taken last
        self.batch = self.sprites.batch(self.font.sheet, self.shader)
        self._add_rows(old, new)

    def _add_rows(self, start: int, stop: int) -> None:
        table = self.table
        if len(table) != start:
            raise RuntimeError(
                f"the sprite batch of font {self.font.name} has {len(table)} rows, expected "
                f"{start}: only its glyph pool may add sprites to it"
            )
        sheet = self.font.sheet
        table.add_many(-np.arange(start + 1, stop + 1), scale=0, color=1,
                       grid=(sheet.columns, sheet.rows))


def _color(value: Sequence[float], field: str) -> tuple[float, ...]:
    rgba = tuple(float(c) for c in value)
    if len(rgba) == 3:
        rgba = (*rgba, 1.0)
    if len(rgba) != 4 or not all(np.isfinite(rgba)):
        raise ValueError(f"{field} = {value!r}: expected 3 or 4 finite numbers")
    return rgba


def _position(value: Sequence[float], field: str) -> tuple[float, float]:
    pair = tuple(float(c) for c in value)
    if len(pair) != 2 or not all(np.isfinite(pair)):
        raise ValueError(f"{field} = {value!r}: expected 2 finite numbers")
    return pair  # type: ignore[return-value]


def _choice(options: Sequence[str]) -> Callable[[Any, str], str]:
    def check(value: Any, field: str) -> str:
        if value not in options:
            raise ValueError(f"{field} = {value!r}: expected one of {', '.join(options)}")
        return value

    return check


def _positive(value: Any, field: str) -> float:
    number = float(value)
    if not (np.isfinite(number) and number > 0):
        raise ValueError(f"{field} = {value!r}: expected a finite number > 0")
    return number


def _wrap_width(value: Any, field: str) -> float | None:
    return None if value is None else _positive(value, field)


def _bounded(limit: float) -> Callable[[Any, str], float]:
    def check(value: Any, field: str) -> float:
        number = float(value)
        if not 0 < number <= limit:  # also refuses NaN
            raise ValueError(f"{field} = {value!r}: expected a finite number in (0, {limit:g}]")
        return number

    return check


def _string(value: Any, field: str) -> str:
    if not isinstance(value, str):
        raise TypeError(f"{field} = {value!r}: expected a str")
    try:
        value.encode("utf-8")
    except UnicodeEncodeError as error:  # the renderer could never draw it
        raise ValueError(f"{field} = {value!r}: {surrogate_message(error)}") from None
    return value


def _font(value: Any, field: str) -> Font:
    if value is None:
        return Font.default()
    if not isinstance(value, Font):
        raise TypeError(f"{field} = {value!r}: expected a Font (or None for the default font)")
    return value


class _Setting:
    """A checked attribute of ``Text``; setting it lays the text out again at the next frame."""

    def __init__(self, check: Callable[[Any, str], Any], doc: str) -> None:
        self.check = check
        self.__doc__ = doc

    def __set_name__(self, owner: type, name: str) -> None:
        self.field = f"{owner.__name__}.{name}"
        self.attribute = f"_{name}"

    def __get__(self, text: Text | None, owner: type) -> Any:
        return self if text is None else getattr(text, self.attribute)

    def __set__(self, text: Text, value: Any) -> None:
        setattr(text, self.attribute, self.check(value, self.field))
        text._dirty = True


class Text:
    """A text component: ``text`` in ``font`` (None: the built-in pixel font) placed at
    ``position`` (world units; pixels under a ``Camera2D()``), drawn by every 2D camera.

    ``align`` (left, center, right) places each line; ``anchor`` (baseline of the first line,
    top, middle, bottom of the block) is where ``position`` is. ``width`` (world units) wraps
    lines at spaces; ``line_spacing`` multiplies the font's line height; ``color`` is RGBA;
    ``scale`` multiplies the font's pixels. ``snap`` rounds glyph corners to whole units, so
    that with one unit per pixel and a whole ``scale`` every texel lands on one pixel.
    Assign any of them at any time; the text is laid out again at the next render frame.

    On an entity with a ``Transform``, that Transform places it: ``position`` is then the
    Transform's world x, y (read each frame, so a text parented to a moving thing follows it);
    the text's own ``position`` is used again once the Transform is gone.
    """

    text = _Setting(_string, "The characters shown (``\\n`` breaks a line).")
    font = _Setting(_font, "The font (its atlas); None gives the built-in pixel font.")
    position = _Setting(_position, "The anchor point in world units.")
    align = _Setting(_choice(tuple(ALIGN)), "left, center or right: how lines line up.")
    anchor = _Setting(_choice(ANCHORS), "Which point of the block ``position`` is.")
    width = _Setting(_wrap_width, "Wrap width in world units, or None.")
    line_spacing = _Setting(_bounded(MAX_LINE_SPACING), "Multiplies the font's line height.")
    color = _Setting(lambda v, f: _color(v, f), "RGBA multiplier of every glyph.")
    scale = _Setting(_bounded(MAX_SCALE), "World units per font pixel.")
    snap = _Setting(lambda v, f: bool(v), "Round glyph corners to whole world units.")

    def __init__(
        self,
        text: str = "",
        font: Font | None = None,
        position: Sequence[float] = (0.0, 0.0),
        *,
        align: str = "left",
        anchor: str = "baseline",
        width: float | None = None,
        line_spacing: float = 1.0,
        color: Sequence[float] = (1.0, 1.0, 1.0, 1.0),
        scale: float = 1.0,
        snap: bool = True,
    ) -> None:
        self.text = text
        self.font = font
        self.position = position
        self.align = align
        self.anchor = anchor
        self.width = width
        self.line_spacing = line_spacing
        self.color = color
        self.scale = scale
        self.snap = snap
        self.entity: int | None = None
        self._store: Texts | None = None
        self._placed: tuple[float, float] | None = None  # by the entity's Transform
        self.lines = 0
        self.size = (0.0, 0.0)
        self._glyphs: list[Glyph] = []
        self._slots = np.zeros(0, np.int64)
        self._pool: GlyphPool | None = None

    def __repr__(self) -> str:
        return f"Text({self._text!r}, font={self._font.name!r}, position={self._position})"

    @property
    def glyphs(self) -> list[Glyph]:
        """The message: one glyph per character, as of the last layout (a copy of the list)."""
        return list(self._glyphs)

    def _resize(self, pool: GlyphPool, count: int) -> np.ndarray:
        """Hold ``count`` glyphs of ``pool``; returns their slots."""
        if pool is not self._pool:
            self._release()
            self._pool = pool
        have = len(self._glyphs)
        if count > len(self._slots):
            self._slots = np.concatenate([self._slots[:have], np.zeros(count, np.int64)])
        if count > have:
            taken = pool.take(count - have)
            self._slots[have:count] = taken
            self._glyphs.extend(map(pool.glyphs.__getitem__, taken))
        elif count < have:
            pool.give(self._slots[count:have])
            del self._glyphs[count:]
        return self._slots[:count]

    def _release(self) -> None:
        if self._pool is not None:
            self._pool.give(self._slots[: len(self._glyphs)])
        self._glyphs.clear()
        self._pool = None


class Texts(Store):
    """Resource: the glyph pools of the App's world and the system that lays out the texts
    changed since the last frame into their sprite rows (a store of Text components: a bound
    text's rows are its glyphs')."""

    kind = Text

    def __init__(
        self, sprites: Sprites, world: str | None = None, transforms: Transforms | None = None
    ) -> None:
        super().__init__(world)
        self.sprites = sprites
        self.transforms = transforms
        self.shader = sprite_shader()  # its own instance: the glyph batches are the pools' only
        self.pools: dict[int, GlyphPool] = {}

    def pool(self, font: Font) -> GlyphPool:
        """The glyph pool of ``font``."""
        found = self.pools.get(id(font))
        if found is None or found.font is not font:
            found = self.pools[id(font)] = GlyphPool(font, self.sprites, self.shader)
        return found

    def adopt(self, entity: int, text: Text) -> None:
        text._dirty = True

    def disown(self, entity: int, text: Text) -> None:
        text._release()

    def place(self, alpha: float = 1.0) -> None:
        """Note the world x, y of each text's Transform (the matrices of this frame, ``alpha``
        of the way from the last step); a text whose place changed is laid out again."""
        placed = esper.get_components(Text, Transform) if self.transforms is not None else []
        if placed:
            assert self.transforms is not None
            self.transforms.update(alpha)
        table = self.transforms.table if self.transforms is not None else None
        on_transform = set()
        for entity, (text, _) in placed:
            on_transform.add(entity)
            x, y = table.world[table.row(entity), :2, 3].tolist()
            if text._placed != (x, y):
                text._placed, text._dirty = (x, y), True
        for entity, text in self.bound.items():
            if text._placed is not None and entity not in on_transform:
                text._placed, text._dirty = None, True

    def update(self, alpha: float = 1.0) -> None:
        """Bind new Text components, free the glyphs of removed ones, place and lay out changed
        texts, and put the glyph batches last so that text draws over the other sprites."""
        self.sync()
        self.place(alpha)
        for pool in [p for p in self.pools.values() if p.generation != p.font.generation]:
            self._reloaded(pool)
        changed: dict[int, list[Text]] = {}
        for _, text in self._watch.current():  # in the world's order, as bound
            if text._dirty:
                changed.setdefault(id(text._font), []).append(text)
        for texts in changed.values():
            self._lay_out(texts)
        for pool in self.pools.values():
            pool.release_unused()
        batches = self.sprites.batches
        mine = [pool.batch for pool in self.pools.values()]
        for key in [key for key, batch in batches.items() if batch in mine]:
            batches[key] = batches.pop(key)

    def _reloaded(self, pool: GlyphPool) -> None:
        """Drop the pool of a reloaded font (its batch draws the old atlas); its texts are laid
        out again, from a new pool."""
        del self.pools[id(pool.font)]
        if pool.batch is not None:
            pool.batch.table.clear()  # an empty batch: render drops it and frees the old atlas
        for text in self.bound.values():
            if text._pool is pool:
                text._pool, text._dirty = None, True
                text._glyphs.clear()

    def _lay_out(self, texts: list[Text]) -> None:
        """Lay out changed texts of one font together, into the rows of their glyphs."""
        font = texts[0]._font
        pool = self.pool(font)
        placed = layout_many(
            font, [t._text for t in texts],
            [None if t._width is None else t._width / t._scale for t in texts],
            [t._line_spacing for t in texts], [t._align for t in texts],
            [t._anchor for t in texts],
        )
        slots = [t._resize(pool, len(t._text)) for t in texts]
        for t, lines, width, height in zip(texts, placed.lines.tolist(), placed.width.tolist(),
                                           placed.height.tolist(), strict=True):
            t._dirty = False
            t.lines = lines
            t.size = (width * t._scale, height * t._scale)
        if not len(placed.codes):
            return
        rows = np.concatenate(slots)
        of_text = placed.text
        scale = np.array([t._scale for t in texts], np.float32)[of_text][:, None]
        corners = np.stack([placed.x, placed.y], axis=1)
        corners -= np.array(font.origin, np.float32)
        corners *= scale
        corners += np.array([t._position if t._placed is None else t._placed for t in texts],
                            np.float32)[of_text]
        snap = np.array([t._snap for t in texts])[of_text]
        corners[snap] = np.floor(corners[snap] + np.float32(0.5))
        size = np.array(font.cell, np.float32) * scale
        corners += size / 2
        table = pool.table
        for column in ("position", "previous_position", "latest_position"):
            getattr(table, column)[rows] = corners
        table.scale[rows] = size * placed.visible[:, None]
        table.frame[rows] = placed.index
        table.color[rows] = np.array([t._color for t in texts], np.float32)[of_text]
        pool.codes[rows] = placed.codes
