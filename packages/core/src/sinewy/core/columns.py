"""Structure-of-arrays component storage for the hot numeric data of many entities.

esper keeps entity identity and queries; a ``Table`` keeps, for the entities added to it, one
numpy column per component (allocated from an ``Arena``), indexed by a dense per-entity row.
Systems work on whole columns at once::

    table = Table(arena, {"position": ((3,), np.float32), "velocity": ((3,), np.float32)})
    table.add(entity, position=(0, 1, 0))
    table.position += table.velocity * dt      # writes the live rows in place

``table.<column>`` is a ``ColumnView`` of the live rows ``[0, len(table))``. Assigning to a
column (``table.position = value``, and so ``+=``) writes into the live rows; it never replaces
the column. A view kept while rows are added or removed keeps its old length; one kept across
growth (``add``/``add_many`` past the capacity reallocates and gives the old memory back to the
arena) or ``free()`` is stale: using it raises ``StaleColumnError`` instead of reading memory
that the arena may have handed to someone else. So take the view afresh each frame.
Removing while looping over a ``table.entities`` view taken before the loop visits every entity
once (swap-remove copies the last row into the hole, and the view still holds it at the end).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, DTypeLike
from sinewy.core.errors import SinewyError

ColumnSpec = tuple[tuple[int, ...], DTypeLike]
"""A column's per-row shape (``()`` for a scalar) and dtype."""


class StaleColumnError(SinewyError, RuntimeError):
    """A column view used after its table reallocated or freed the memory it points at."""


class _Storage:
    """One allocation of a table's columns; ``stale`` (why) once the table moved off it."""

    __slots__ = ("stale", "table")

    def __init__(self, table: str) -> None:
        self.table = table
        self.stale: str | None = None


class ColumnView(np.ndarray):
    """A numpy view of a table's live rows that refuses to be used once stale.

    Indexing, iteration, ufuncs (arithmetic, ``out=``, reductions), numpy functions and the
    methods ``copy astype tolist tobytes item fill`` check the view's storage and raise
    ``StaleColumnError`` when the table has grown or been freed since the view was taken.
    Slices and reshapes of a view are checked views too; copies and results are never stale
    (``np.asarray(view)`` gives an unchecked plain view). The check costs a few microseconds per
    numpy call on a view, whatever the number of rows.
    """

    _storage: _Storage | None = None
    _column: str = ""

    def __array_finalize__(self, obj: Any) -> None:
        if obj is not None and self.base is obj:  # a view of a view (copies own their memory)
            self._storage = getattr(obj, "_storage", None)
            self._column = getattr(obj, "_column", "")

    def _check(self) -> None:
        storage = self._storage
        if storage is not None and storage.stale is not None:
            raise StaleColumnError(
                f"table {storage.table!r}: this view of {self._column!r} was taken before "
                f"{storage.stale}, which gave its memory back to the arena; take "
                f"table.{self._column} afresh (each frame, and after adding rows)"
            )

    def __getitem__(self, key: Any) -> Any:
        self._check()
        return super().__getitem__(key)

    def __setitem__(self, key: Any, value: Any) -> None:
        self._check()
        super().__setitem__(key, value)

    def __array_ufunc__(self, ufunc: np.ufunc, method: str, *inputs: Any, **kwargs: Any) -> Any:
        out = kwargs.get("out")
        if out is not None:
            kwargs["out"] = tuple([_plain(array) for array in out])
        result = getattr(ufunc, method)(*[_plain(array) for array in inputs], **kwargs)
        if out is None:
            return result
        return out if type(result) is tuple else out[0]

    def __array_function__(self, func: Any, types: Any, args: Any, kwargs: Any) -> Any:
        for arg in (*args, *kwargs.values()):
            for item in arg if isinstance(arg, list | tuple) else (arg,):
                if isinstance(item, ColumnView):
                    item._check()
        return super().__array_function__(func, types, args, kwargs)

    def __repr__(self) -> str:
        storage = self._storage
        if storage is not None and storage.stale is not None:
            return f"<stale view of column {self._column!r} of table {storage.table!r}>"
        return repr(self.view(np.ndarray))


def _checked(name: str) -> Any:
    """An ndarray method of ``ColumnView`` that checks the view first (the methods that read or
    write its memory without going through indexing or a ufunc)."""
    method = getattr(np.ndarray, name)

    def checked(self: ColumnView, *args: Any, **kwargs: Any) -> Any:
        self._check()
        return method(self, *args, **kwargs)

    checked.__name__, checked.__doc__ = name, method.__doc__
    return checked


for _name in ("copy", "astype", "tolist", "tobytes", "item", "fill"):
    setattr(ColumnView, _name, _checked(_name))


def _plain(array: Any) -> Any:
    """``array`` as a plain ndarray view if it is a (checked) ``ColumnView``."""
    if type(array) is ColumnView:
        storage = array._storage
        if storage is not None and storage.stale is not None:
            array._check()
        return array.view(np.ndarray)
    return array


class ArrayAllocator(Protocol):
    """What a Table needs from ``sinewy.core.alloc.Arena``."""

    def alloc_array(self, shape: tuple[int, ...], dtype: DTypeLike) -> np.ndarray: ...

    def free_array(self, array: np.ndarray) -> None: ...


class Table:
    """Columns ``{name: (row_shape, dtype)}`` for up to ``capacity`` rows before growing.

    Rows are dense: ``remove`` moves the last row into the hole (swap-remove), so row numbers
    change; look them up with ``row(entity)`` and ``entities`` (row -> entity id).
    ``table.<column>`` is the live rows' ``ColumnView``; ``table.<column> = value`` (and ``+=``)
    writes ``value`` into the live rows, broadcasting as numpy does.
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
        self._storage = _Storage(name)
        self._entities_view: ColumnView | None = None
        self._generation = 0
        self._reallocate(capacity)

    @property
    def columns(self) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
        """The column specs, normalised: ``{name: (row_shape, dtype)}``."""
        return dict(self._specs)

    @property
    def generation(self) -> int:
        """Counts the changes of which entity is in which row (adds, removes, clears), so that
        a cached join (``Join``) knows when to look again."""
        return self._generation

    @property
    def capacity(self) -> int:
        """Rows held before the next growth."""
        return self._capacity

    @property
    def entities(self) -> ColumnView:
        """Entity id of each live row, int64 ``(len,)`` (a read-only view, stale once the table
        grows)."""
        view = self._entities_view
        if view is None:
            view = self._entities_view = self._view(self._entities, "entities")
            view.flags.writeable = False
        return view

    def __len__(self) -> int:
        return self._len

    def __contains__(self, entity: object) -> bool:
        return entity in self._rows

    def __getattr__(self, column: str) -> ColumnView:
        # Only called when the column's view is not cached in the instance dict (as it is from
        # the first use until the rows change), so the common lookup costs nothing extra.
        data = self.__dict__.get("_data")
        if data is not None and column in data:
            view = self.__dict__[column] = self._view(data[column], column)
            return view
        raise AttributeError(f"table {self.__dict__.get('name')!r} has no column {column!r}")

    def __setattr__(self, name: str, value: Any) -> None:
        if name.startswith("_") or name == "name" or name not in self._specs:
            if name.startswith("_") or name == "name" or hasattr(type(self), name):
                object.__setattr__(self, name, value)
                return
            raise AttributeError(
                f"table {self.name!r} has no column {name!r} (columns: {', '.join(self._specs)})"
            )
        if value is self.__dict__.get(name):  # ``table.c += x``: already written in place
            return
        live = self._data[name][: self._len]
        if isinstance(value, ColumnView):
            value._check()
            if value._storage is self._storage and len(value) != self._len:
                raise ValueError(
                    f"table {self.name!r}, column {name!r}: assigned a view of {len(value)} "
                    f"rows taken before rows were added or removed (the table has {self._len}); "
                    f"take table.{name} afresh"
                )
        try:
            live[...] = value
        except (ValueError, TypeError) as exc:
            raise ValueError(
                f"table {self.name!r}, column {name!r}: cannot assign {np.shape(value)} values "
                f"to the {live.shape} live rows ({exc})"
            ) from None

    def column(self, name: str) -> ColumnView:
        """The live rows of column ``name`` (same as ``table.<name>``)."""
        if name not in self._data:
            raise KeyError(f"table {self.name!r} has no column {name!r}; it has {list(self._data)}")
        return getattr(self, name)

    def _view(self, array: np.ndarray, column: str) -> ColumnView:
        view = array[: self._len].view(ColumnView)
        view._storage, view._column = self._storage, column
        return view

    def row(self, entity: int) -> int:
        """The row of ``entity``; KeyError when it has none."""
        try:
            return self._rows[entity]
        except KeyError:
            raise KeyError(f"entity {entity} has no row in table {self.name!r}") from None

    def rows_of(self, entities: ArrayLike) -> np.ndarray:
        """The row of each of ``entities`` (intp), -1 where the entity has none."""
        wanted = np.asarray(entities, np.int64).reshape(-1)
        theirs = np.asarray(self._entities[: self._len])
        if not len(theirs):
            return np.full(len(wanted), -1, np.intp)
        order = np.argsort(theirs)
        at = np.minimum(np.searchsorted(theirs[order], wanted), len(theirs) - 1)
        return np.where(theirs[order][at] == wanted, order[at], -1).astype(np.intp)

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
        self._forget_views()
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
        self._forget_views()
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
        self._forget_views()

    def clear(self) -> None:
        """Drop every row (the storage is kept)."""
        self._rows.clear()
        self._len = 0
        self._forget_views()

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
        self._retire("the table was freed")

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
            self._retire(f"the table grew from {self._capacity} to {capacity} rows")
        self._data, self._entities, self._capacity = fresh, entities, capacity

    def _forget_views(self) -> None:
        """Drop the cached views: the live rows changed."""
        self._generation += 1
        cached = self.__dict__
        for column in self._specs:
            cached.pop(column, None)
        self._entities_view = None

    def _retire(self, why: str) -> None:
        """Mark every view of the current storage stale (its memory went back to the arena)."""
        self._storage.stale = why
        self._storage = _Storage(self.name)
        self._forget_views()


_RESERVED = frozenset(dir(Table)) | {"name"}


class Join:
    """The rows of the entities that two tables share: ``rows()`` gives ``(left, right)``, the
    row of each shared entity in each table (in ``left``'s row order), looked up again only
    after either table's rows changed (``Table.generation``)."""

    def __init__(self, left: Table, right: Table) -> None:
        self.left, self.right = left, right
        self._key: tuple[int, int] | None = None
        self._rows = (np.zeros(0, np.intp), np.zeros(0, np.intp))

    def rows(self) -> tuple[np.ndarray, np.ndarray]:
        """``(left rows, right rows)`` of the shared entities (do not modify them)."""
        left, right = self.left, self.right
        key = (left.generation, right.generation)
        if key != self._key:
            theirs = right.rows_of(left.entities)
            ours = np.flatnonzero(theirs >= 0)
            self._rows, self._key = (ours, theirs[ours]), key
        return self._rows


class TableRow:
    """Mixin of a component whose values live in its own ``_values`` until a
    ``sinewy.core.store.Store`` adopts it, then in its row of the store's table (the store sets
    ``entity`` and ``_row_table``). ``Transform``, ``Sprite`` and ``Collider`` are such
    components."""

    _values: dict[str, Any]
    _store: Any = None
    _row_table: Table | None = None
    entity: int | None = None

    def _table(self) -> Table | None:
        """The table that holds this component's row; None while it holds its own values."""
        return self._row_table

    def _live(self, column: str) -> Any:
        """A column's value where it lives now: a view of the table row, or the own value."""
        table = self._table()
        if table is None:
            return self._values[column]
        return getattr(table, column)[table.row(self.entity)]

    def _set(self, column: str, value: Any) -> None:
        """Write a column's value where it lives now."""
        table = self._table()
        if table is None:
            self._values[column] = value
        else:
            getattr(table, column)[table.row(self.entity)] = value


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
