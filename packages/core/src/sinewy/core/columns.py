"""Structure-of-arrays component storage for the hot numeric data of many entities.

esper keeps entity identity and queries; a ``Table`` keeps, for the entities added to it, one
numpy column per component (allocated from an ``Arena``), indexed by a dense per-entity row.
Systems work on whole columns at once::

    table = Table(arena, {"position": ((3,), np.float32), "velocity": ((3,), np.float32)})
    table.add(entity, position=(0, 1, 0))
    table.position += table.velocity * dt

``table.<column>`` is a view of the live rows ``[0, len(table))``; it stays valid until the table
next grows (``add``/``add_many`` past the capacity reallocates), so take it afresh each frame.
Removing while looping over a ``table.entities`` view taken before the loop visits every entity
once (swap-remove copies the last row into the hole, and the view still holds it at the end).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, DTypeLike

ColumnSpec = tuple[tuple[int, ...], DTypeLike]
"""A column's per-row shape (``()`` for a scalar) and dtype."""


class ArrayAllocator(Protocol):
    """What a Table needs from ``sinewy.core.alloc.Arena``."""

    def alloc_array(self, shape: tuple[int, ...], dtype: DTypeLike) -> np.ndarray: ...

    def free_array(self, array: np.ndarray) -> None: ...


class Table:
    """Columns ``{name: (row_shape, dtype)}`` for up to ``capacity`` rows before growing.

    Rows are dense: ``remove`` moves the last row into the hole (swap-remove), so row numbers
    change; look them up with ``row(entity)`` and ``entities`` (row -> entity id).
    """

    def __init__(
        self,
        arena: ArrayAllocator,
        columns: Mapping[str, ColumnSpec],
        capacity: int = 1024,
        *,
        name: str = "table",
    ) -> None:
        if capacity < 1:
            raise ValueError(f"table {name!r}: capacity must be >= 1, got {capacity}")
        self.name = name
        self._arena = arena
        self._specs = normalise_columns(columns, name)
        self._rows: dict[int, int] = {}
        self._len = 0
        self._capacity = 0
        self._data: dict[str, np.ndarray] = {}
        self._entities = np.empty(0, np.int64)
        self._reallocate(capacity)

    @property
    def columns(self) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
        """The column specs, normalised: ``{name: (row_shape, dtype)}``."""
        return dict(self._specs)

    @property
    def capacity(self) -> int:
        """Rows held before the next growth."""
        return self._capacity

    @property
    def entities(self) -> np.ndarray:
        """Entity id of each live row, int64 ``(len,)`` (a read-only view, valid until the table
        next grows)."""
        view = self._entities[: self._len]
        view.flags.writeable = False
        return view

    def __len__(self) -> int:
        return self._len

    def __contains__(self, entity: object) -> bool:
        return entity in self._rows

    def __getattr__(self, column: str) -> np.ndarray:
        data = self.__dict__.get("_data")
        if data is not None and column in data:
            return data[column][: self.__dict__["_len"]]
        raise AttributeError(f"table {self.__dict__.get('name')!r} has no column {column!r}")

    def column(self, name: str) -> np.ndarray:
        """The live rows of column ``name`` (same as ``table.<name>``)."""
        if name not in self._data:
            raise KeyError(f"table {self.name!r} has no column {name!r}; it has {list(self._data)}")
        return self._data[name][: self._len]

    def row(self, entity: int) -> int:
        """The row of ``entity``; KeyError when it has none."""
        try:
            return self._rows[entity]
        except KeyError:
            raise KeyError(f"entity {entity} has no row in table {self.name!r}") from None

    def add(self, entity: int, **values: ArrayLike) -> int:
        """Give ``entity`` a new row (columns not given are zero) and return the row."""
        if entity in self._rows:
            raise ValueError(f"entity {entity} already has a row in table {self.name!r}")
        converted = self._convert(values, ())
        if self._len == self._capacity:
            self._reallocate(max(2 * self._capacity, 1))
        row = self._len
        self._entities[row] = entity
        for column, array in self._data.items():
            array[row] = converted.get(column, 0)
        self._rows[entity] = row
        self._len += 1
        return row

    def add_many(self, entities: Sequence[int] | np.ndarray, **values: ArrayLike) -> np.ndarray:
        """Rows for many entities at once; ``values[c]`` has shape ``(n, *row_shape)`` or
        broadcasts to it. Returns the new rows."""
        ids = np.asarray(entities, dtype=np.int64).reshape(-1)
        n = len(ids)
        clashes = [int(e) for e in ids if int(e) in self._rows]
        if clashes or len(np.unique(ids)) != n:
            raise ValueError(
                f"table {self.name!r}: entities already present or repeated: "
                f"{clashes[:5] or 'repeated ids'}"
            )
        converted = self._convert(values, (n,))
        if self._len + n > self._capacity:
            self._reallocate(max(2 * self._capacity, self._len + n))
        rows = np.arange(self._len, self._len + n)
        self._entities[rows] = ids
        for column, array in self._data.items():
            array[self._len : self._len + n] = converted.get(column, 0)
        self._rows.update(zip(ids.tolist(), rows.tolist(), strict=True))
        self._len += n
        return rows

    def remove(self, entity: int) -> None:
        """Drop ``entity``'s row; the last row moves into its place."""
        row = self.row(entity)
        del self._rows[entity]
        last = self._len - 1
        if row != last:
            moved = int(self._entities[last])
            self._entities[row] = moved
            for array in self._data.values():
                array[row] = array[last]
            self._rows[moved] = row
        self._len = last

    def clear(self) -> None:
        """Drop every row (the storage is kept)."""
        self._rows.clear()
        self._len = 0

    def free(self) -> None:
        """Give the storage back to the arena (once); the table is empty, and adding to it again
        allocates afresh."""
        if not self._capacity:
            return
        for array in (*self._data.values(), self._entities):
            self._arena.free_array(array)
        self._data = {}
        self._entities = np.empty(0, np.int64)
        self._rows.clear()
        self._len = self._capacity = 0

    def _convert(self, values: Mapping[str, ArrayLike], batch: tuple[int, ...]) -> dict[str, Any]:
        converted = {}
        for column, value in values.items():
            if column not in self._specs:
                raise KeyError(
                    f"table {self.name!r} has no column {column!r}; it has {list(self._specs)}"
                )
            shape, dtype = self._specs[column]
            try:
                converted[column] = np.broadcast_to(np.asarray(value, dtype=dtype), batch + shape)
            except (ValueError, TypeError) as exc:
                raise ValueError(
                    f"table {self.name!r}, column {column!r}: expected {dtype} values of shape "
                    f"{batch + shape}, got {np.shape(value)} ({exc})"
                ) from None
        return converted

    def _reallocate(self, capacity: int) -> None:
        fresh: dict[str, np.ndarray] = {}
        try:
            for column, (shape, dtype) in self._specs.items():
                fresh[column] = self._arena.alloc_array((capacity, *shape), dtype)
            entities = self._arena.alloc_array((capacity,), np.int64)
        except BaseException:
            for array in fresh.values():
                self._arena.free_array(array)
            raise
        n = self._len
        for column, array in fresh.items():
            if self._capacity:
                array[:n] = self._data[column][:n]
                self._arena.free_array(self._data[column])
        entities[:n] = self._entities[:n]
        if self._capacity:
            self._arena.free_array(self._entities)
        self._data, self._entities, self._capacity = fresh, entities, capacity


_RESERVED = frozenset(dir(Table)) | {"name"}


def normalise_columns(
    columns: Mapping[str, ColumnSpec], table: str = "table"
) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """``columns`` checked, with shapes as int tuples and dtypes as ``np.dtype``."""
    if not columns:
        raise ValueError(f"table {table!r}: needs at least one column")
    return {column: _check_spec(table, column, spec) for column, spec in columns.items()}


def _check_spec(table: str, column: str, spec: ColumnSpec) -> tuple[tuple[int, ...], np.dtype]:
    if not column.isidentifier() or column.startswith("_") or column in _RESERVED:
        raise ValueError(
            f"table {table!r}: column name {column!r} must be an identifier, not start with '_' "
            f"and not be a Table attribute"
        )
    try:
        shape, dtype = spec
        shape = tuple(int(d) for d in shape)
        dtype = np.dtype(dtype)
    except (TypeError, ValueError):
        raise ValueError(
            f"table {table!r}, column {column!r}: expected (row_shape, dtype), got {spec!r}"
        ) from None
    if any(d < 1 for d in shape):
        raise ValueError(f"table {table!r}, column {column!r}: row shape {shape} has a zero size")
    return shape, dtype
