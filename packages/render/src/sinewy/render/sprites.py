"""2D sprites and sprite sheets, drawn instanced: one draw call per texture and shader.

Per-sprite numbers live in one ``Table`` per (texture, shader) batch; each frame they are packed
into one staging array and written to one storage buffer, and each batch is one instanced draw.
Game code can move many sprites at once through the batch columns (``batch.table.position``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import moderngl
import numpy as np
from sinewy.core.columns import Join, Table, TableRow
from sinewy.core.store import Store
from sinewy.render.material import Texture
from sinewy.render.shader import Shader, require_inputs, sprite_shader

if TYPE_CHECKING:
    from sinewy.core.alloc import Arena
    from sinewy.render.transform import Transforms

SPRITE_COLUMNS = {
    "position": ((2,), np.float32),
    "rotation": ((), np.float32),
    "scale": ((2,), np.float32),
    "color": ((4,), np.float32),
    "frame": ((), np.float32),
    "grid": ((2,), np.float32),  # the sheet's columns and rows
    "previous_position": ((2,), np.float32),
    "previous_rotation": ((), np.float32),
    "latest_position": ((2,), np.float32),
    "latest_rotation": ((), np.float32),
}
SPRITE_INPUTS = ("in_corner", "u_view_proj", "u_base", "u_count", "u_block")  # set by draw()
_STRIDE = 16  # floats per sprite in the storage buffer: see shaders/sprite.vert
BLOCK = 64  # quads drawn by one instance
DRAW_CHUNK = 2048  # sprites per draw call (a multiple of BLOCK)
_CORNERS = np.array([[-0.5, -0.5], [0.5, -0.5], [-0.5, 0.5], [0.5, 0.5]], np.float32)
_BLOCK_VERTICES = np.concatenate(
    [np.c_[_CORNERS, np.full(4, quad, np.float32)] for quad in range(BLOCK)]
).astype(np.float32)
_BLOCK_INDICES = (
    np.array([0, 1, 2, 2, 1, 3], np.uint32) + 4 * np.arange(BLOCK, dtype=np.uint32)[:, None]
).ravel()


class SpriteSheet:
    """A texture cut into a grid of ``columns`` x ``rows`` equal frames; frame 0 is top-left."""

    def __init__(self, texture: Texture, columns: int = 1, rows: int = 1) -> None:
        width, height = texture.size
        if columns < 1 or rows < 1 or width % columns or height % rows:
            raise ValueError(
                f"sprite sheet {texture.name}: {columns}x{rows} frames do not divide its "
                f"{width}x{height} pixels evenly"
            )
        self.texture = texture
        self.columns = columns
        self.rows = rows

    @classmethod
    def from_file(
        cls, path: str | Path, columns: int = 1, rows: int = 1, *, filter: str = "nearest"
    ) -> SpriteSheet:
        """Load a sheet image with Pillow."""
        return cls(Texture.from_file(path, filter=filter), columns, rows)

    @property
    def frame_count(self) -> int:
        """Number of frames in the sheet."""
        return self.columns * self.rows

    @property
    def frame_size(self) -> tuple[int, int]:
        """(width, height) of one frame in pixels."""
        width, height = self.texture.size
        return width // self.columns, height // self.rows


def _pair(value: Sequence[float] | float, field: str) -> np.ndarray:
    array = np.broadcast_to(np.asarray(value, np.float32), (2,)) if np.ndim(value) == 0 else (
        np.asarray(value, np.float32)
    )
    if array.shape != (2,) or not np.all(np.isfinite(array)):
        raise ValueError(f"Sprite.{field} = {value!r}: expected 2 finite numbers")
    return array


def _number(value: float, field: str) -> np.float32:
    try:
        number = np.float32(value)
    except (TypeError, ValueError):
        number = np.float32(np.nan)
    if np.ndim(value) != 0 or not np.isfinite(number):
        raise ValueError(f"Sprite.{field} = {value!r}: expected a finite number")
    return number


def _color(value: Sequence[float]) -> np.ndarray:
    rgba = np.asarray(value, np.float32)
    if rgba.shape == (3,):
        rgba = np.append(rgba, np.float32(1.0))
    if rgba.shape != (4,) or not np.all(np.isfinite(rgba)):
        raise ValueError(f"Sprite.color = {value!r}: expected 3 or 4 finite numbers")
    return rgba


def _check_sheet(sheet: object) -> SpriteSheet:
    if not isinstance(sheet, SpriteSheet):
        raise TypeError(f"Sprite.sheet = {sheet!r}: expected a SpriteSheet")
    return sheet


def _grid(sheet: SpriteSheet) -> np.ndarray:
    return np.array((sheet.columns, sheet.rows), np.float32)


class Sprite(TableRow):
    """A sprite component: a frame of a sheet at ``position`` (2D), ``rotation`` (radians),
    ``scale`` (width, height in world units; default the frame's pixel size), ``color`` (RGBA
    multiplier) and ``frame`` index. Reading gives copies; assign to change.

    On an entity with a ``Transform``, that Transform places it: each frame draws it at the
    Transform's world x, y (z is ignored: 2D is z = 0) turned by its rotation about z, and
    ``position`` and ``rotation`` read back that place (move the Transform instead)."""

    def __init__(
        self,
        sheet: SpriteSheet,
        position: Sequence[float] = (0.0, 0.0),
        rotation: float = 0.0,
        scale: Sequence[float] | float | None = None,
        color: Sequence[float] = (1.0, 1.0, 1.0, 1.0),
        frame: int = 0,
        shader: Shader | None = None,
    ) -> None:
        self._sheet = _check_sheet(sheet)
        self._shader = shader
        self._values: dict[str, object] = {
            "position": _pair(position, "position"),
            "rotation": _number(rotation, "rotation"),
            "scale": _pair(sheet.frame_size if scale is None else scale, "scale"),
            "color": _color(color),
            "frame": _number(frame, "frame"),
            "grid": _grid(sheet),
        }

    @property
    def sheet(self) -> SpriteSheet:
        """The sheet the frame is cut from; assigning one (even of another texture) moves the
        sprite to its batch and keeps its position, scale, colour and frame index."""
        return self._sheet

    @sheet.setter
    def sheet(self, sheet: SpriteSheet) -> None:
        self._sheet = _check_sheet(sheet)
        self._set("grid", _grid(sheet))
        if self._store is not None:
            self._store.rebatch(self)

    @property
    def shader(self) -> Shader | None:
        """The sprite shader (None: the default one); assigning moves it to that batch."""
        return self._shader

    @shader.setter
    def shader(self, shader: Shader | None) -> None:
        self._shader = shader
        if self._store is not None:
            self._store.rebatch(self)

    def _get(self, column: str) -> np.ndarray:
        return np.array(self._live(column))

    position = property(lambda self: self._get("position"),
                        lambda self, v: self._set("position", _pair(v, "position")),
                        doc="Centre in world units (copy).")
    rotation = property(lambda self: float(self._get("rotation")),
                        lambda self, v: self._set("rotation", _number(v, "rotation")),
                        doc="Rotation in radians, counter-clockwise.")
    scale = property(lambda self: self._get("scale"),
                     lambda self, v: self._set("scale", _pair(v, "scale")),
                     doc="Width and height in world units (copy).")
    color = property(lambda self: self._get("color"),
                     lambda self, v: self._set("color", _color(v)),
                     doc="RGBA multiplier (copy); RGB sets alpha 1.")
    frame = property(lambda self: int(self._get("frame")),
                     lambda self, v: self._set("frame", _number(v, "frame")),
                     doc="Frame index in the sheet (wraps around; a fraction is floored).")


class SpriteBatch:
    """All sprites of one texture and shader (from any sheets cut from it): their table and
    their draw call."""

    def __init__(self, arena: Arena, texture: Texture, shader: Shader, capacity: int) -> None:
        self.texture = texture
        self.shader = shader
        self.table: Table = Table(arena, SPRITE_COLUMNS, capacity=capacity, name="sprites")
        self.placed: Join | None = None  # its rows of entities with a Transform

    def __len__(self) -> int:
        return len(self.table)


class Sprites(Store):
    """Resource: every sprite batch of the App's world, their staging array and storage buffer.

    A store of Sprite components (``sinewy.core.store``): each sprite's row is in the batch of
    its texture and shader."""

    kind = Sprite
    interpolated = ("position", "rotation")

    def __init__(self, arena: Arena, capacity: int = 1024, world: str | None = None) -> None:
        super().__init__(world)
        self.arena = arena
        self.capacity = capacity
        self.default_shader = sprite_shader()
        self.interpolate = True
        self.snap = False
        """Round the place a Transform gives a sprite to whole world units (``np.round``, half
        to even), so that pixel art at one unit per pixel stays on whole pixels."""
        self.batches: dict[tuple[int, int], SpriteBatch] = {}
        self._shaders: dict[int, Shader] = {}  # every shader a batch was made with: id -> shader
        self._stage = np.zeros((capacity, _STRIDE), np.float32)
        self._bases: list[int] = []
        self._gpu: dict[int, _SpriteBuffers] = {}
        self._vaos: dict[tuple[int, int], moderngl.VertexArray] = {}

    def __len__(self) -> int:
        return sum(len(batch) for batch in self.batches.values())

    def tables(self) -> list[Table]:
        return [batch.table for batch in self.batches.values()]

    def table_for(self, sprite: Sprite) -> Table:
        return self.batch(sprite.sheet, sprite.shader).table

    def batch(self, sheet: SpriteSheet | Texture, shader: Shader | None = None) -> SpriteBatch:
        """The batch of the sheet's texture drawn with ``shader`` (default: the sprite shader).
        A batch left empty is dropped at the next frame: ask for it when you use it."""
        texture = sheet.texture if isinstance(sheet, SpriteSheet) else sheet
        shader = shader or self.default_shader
        key = (id(texture), id(shader))
        found = self.batches.get(key)
        if found is None:
            found = self.batches[key] = SpriteBatch(self.arena, texture, shader, self.capacity)
            self._shaders[id(shader)] = shader
        return found

    def rebatch(self, sprite: Sprite) -> None:
        """Move a bound sprite to the batch of its sheet's texture and its shader (after either
        changed), keeping its values."""
        old = sprite._row_table
        assert old is not None and sprite.entity is not None
        new = self.table_for(sprite)
        if new is old:
            return
        row = old.row(sprite.entity)
        values = {name: np.array(getattr(old, name)[row]) for name in SPRITE_COLUMNS}
        old.remove(sprite.entity)
        new.add(sprite.entity, **values)
        sprite._row_table = new

    def place(self, transforms: Transforms) -> None:
        """Put each sprite of an entity with a Transform where that Transform is: its world
        matrix's x, y and its rotation about z (already interpolated, as ``transforms.update``
        computed it this frame)."""
        world = transforms.table.world
        for batch in self.batches.values():
            if batch.placed is None or batch.placed.right is not transforms.table:
                batch.placed = Join(batch.table, transforms.table)
            ours, theirs = batch.placed.rows()
            if not len(ours):
                continue
            matrices = world[theirs]
            table = batch.table
            position = np.round(matrices[:, :2, 3]) if self.snap else matrices[:, :2, 3]
            rotation = np.arctan2(matrices[:, 1, 0], matrices[:, 0, 0])
            table.position[ours] = table.previous_position[ours] = position
            table.rotation[ours] = table.previous_rotation[ours] = rotation

    def prepare(
        self, ctx: moderngl.Context, alpha: float = 1.0, transforms: Transforms | None = None
    ) -> None:
        """Pack every sprite into the staging array and write it to the storage buffer once
        (placing those on an entity with a Transform by it first); drop the batches left empty
        (and free their textures)."""
        self.sync()
        if transforms is not None:
            self.place(transforms)
        for key in [key for key, batch in self.batches.items() if not len(batch)]:
            self._drop(ctx, self.batches.pop(key))
        total = len(self)
        if total > len(self._stage):
            self._stage = np.zeros((max(total, 2 * len(self._stage)), _STRIDE), np.float32)
        stage, base = self._stage, 0
        a = np.float32(min(max(alpha, 0.0), 1.0))
        self._bases = []
        for batch in self.batches.values():
            table, count = batch.table, len(batch.table)
            self._bases.append(base)
            rows = stage[base : base + count]
            base += count
            if count:
                _pack(rows, table, a if self.interpolate else np.float32(1))
        storage = self._buffers(ctx, total).storage
        if total:
            storage.write(stage[:total])

    def _drop(self, ctx: moderngl.Context, batch: SpriteBatch) -> None:
        batch.table.free()
        if all(other.texture is not batch.texture for other in self.batches.values()):
            batch.texture.release(ctx)

    def _buffers(self, ctx: moderngl.Context, total: int) -> _SpriteBuffers:
        cached = self._gpu.get(id(ctx))
        needed = max(total, 1) * _STRIDE * 4
        if cached is None or cached.ctx is not ctx:
            cached = self._gpu[id(ctx)] = _SpriteBuffers(
                ctx,
                ctx.buffer(reserve=max(needed, len(self._stage) * _STRIDE * 4), dynamic=True),
                ctx.buffer(_BLOCK_VERTICES.tobytes()),
                ctx.buffer(_BLOCK_INDICES.tobytes()),
            )
        elif cached.storage.size < needed:  # grown as the staging array (doubling)
            cached.storage.release()
            cached.storage = ctx.buffer(
                reserve=max(needed, len(self._stage) * _STRIDE * 4), dynamic=True
            )
        return cached

    def draw(
        self,
        ctx: moderngl.Context,
        view_projection: np.ndarray,
        flush: Callable[[], None] | None = None,
    ) -> int:
        """Draw every batch prepared this frame, ``DRAW_CHUNK`` sprites per draw call with
        ``flush`` (glFlush) after each, so that a software rasteriser draws one chunk on its
        threads while the next is queued; returns the number of draw calls."""
        buffers = self._buffers(ctx, len(self))
        buffers.storage.bind_to_storage_buffer(0)
        matrix = np.ascontiguousarray(view_projection.T, np.float32).tobytes()
        calls = 0
        for base, batch in zip(self._bases, self.batches.values(), strict=True):
            count = len(batch)
            if not count:
                continue
            program = batch.shader.program(ctx)
            key = (id(ctx), id(program))
            vao = self._vaos.get(key)
            if vao is None:
                require_inputs(batch.shader, program, SPRITE_INPUTS, "sprite")
                vao = self._vaos[key] = ctx.vertex_array(
                    program, [(buffers.block, "3f", "in_corner")], index_buffer=buffers.indices
                )
            program["u_view_proj"].write(matrix)
            program["u_block"].value = BLOCK
            batch.texture.texture(ctx).use(0)
            if "u_texture" in program:
                program["u_texture"].value = 0
            for first in range(0, count, DRAW_CHUNK):
                chunk = min(DRAW_CHUNK, count - first)
                program["u_base"].value = base + first
                program["u_count"].value = chunk
                vao.render(moderngl.TRIANGLES, instances=-(-chunk // BLOCK))
                calls += 1
                if flush is not None:
                    flush()
        return calls

    def release(self, ctx: moderngl.Context) -> None:
        """Free the GL objects made for ``ctx``."""
        for key in [k for k in self._vaos if k[0] == id(ctx)]:
            self._vaos.pop(key).release()
        cached = self._gpu.pop(id(ctx), None)
        if cached is not None:
            for buffer in (cached.storage, cached.block, cached.indices):
                buffer.release()
        for batch in self.batches.values():
            batch.texture.release(ctx)
        for shader in self._shaders.values():
            shader.release(ctx)


@dataclass(eq=False)
class _SpriteBuffers:
    ctx: moderngl.Context
    storage: moderngl.Buffer  # the packed sprites
    block: moderngl.Buffer  # BLOCK quads: corner x, y and quad index
    indices: moderngl.Buffer


def _pack(rows: np.ndarray, table: Table, alpha: np.float32) -> None:
    """Fill staging ``rows`` (see shaders/sprite.vert) from a batch's columns."""
    if alpha < 1:
        previous = table.previous_position
        position = previous + (table.position - previous) * alpha
        previous = table.previous_rotation
        turn = table.rotation - previous  # the short way round, as Transforms' nlerp turns
        turn -= np.float32(2 * np.pi) * np.round(turn / np.float32(2 * np.pi))
        rotation = previous + turn * alpha
    else:
        position, rotation = table.position, table.rotation
    cos, sin = np.cos(rotation), np.sin(rotation)
    width, height = table.scale[:, 0], table.scale[:, 1]
    _copy_rows(rows[:, 0:2], position)
    np.multiply(cos, width, out=rows[:, 4])
    np.multiply(sin, width, out=rows[:, 5])
    np.multiply(-sin, height, out=rows[:, 6])
    np.multiply(cos, height, out=rows[:, 7])
    _copy_rows(rows[:, 8:12], table.color)
    columns, sheet_rows = table.grid[:, 0], table.grid[:, 1]
    frame = _wrap(np.floor(table.frame), columns * sheet_rows)
    column = _wrap(frame.copy(), columns)
    row = (frame - column) / columns  # exact: a whole multiple of columns
    np.divide(column, columns, out=rows[:, 12])
    rows[:, 13] = 1 - (row + 1) / sheet_rows
    np.divide(1, columns, out=rows[:, 14])
    np.divide(1, sheet_rows, out=rows[:, 15])


def _wrap(value: np.ndarray, count: np.ndarray) -> np.ndarray:
    """``value mod count`` in [0, count) for whole numbers (exact below 2**24), in place; a
    small part of the time of ``np.mod``, which calls fmod element by element."""
    value -= np.floor(value / count) * count
    value += count * (value < 0)  # the quotient rounded up
    value -= count * (value >= count)
    return value


def _copy_rows(target: np.ndarray, source: np.ndarray) -> None:
    """``target[:] = source`` for ``(n, k)`` float32 arrays whose rows are contiguous, moving each
    row as one opaque item (numpy copies a few floats per row of a strided array slowly)."""
    row = np.dtype((np.void, source.itemsize * source.shape[1]))
    target.view(row)[:, 0] = np.ascontiguousarray(source).view(row)[:, 0]
