"""sinewy.core.columns.Table: dense rows over arena columns, swap-remove, growth, errors."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sinewy.core.alloc import Arena
from sinewy.core.columns import StaleColumnError, Table, TableRow

LONG = os.environ.get("SINEWY_LONG") == "1"
COLUMNS = {"position": ((3,), np.float32), "mass": ((), np.float64), "flags": ((2,), np.uint8)}


@pytest.fixture
def arena() -> Arena:
    return Arena(1 << 16, growable=True, debug=True)


def test_add_gives_dense_rows_and_zero_defaults(arena: Arena) -> None:
    table = Table(arena, COLUMNS, capacity=4, name="bodies")
    assert table.add(10, position=(1, 2, 3), mass=2.5) == 0
    assert table.add(11, flags=(1, 7)) == 1
    assert len(table) == 2 and 10 in table and 12 not in table
    assert table.position.shape == (2, 3) and table.position.dtype == np.float32
    np.testing.assert_array_equal(table.position, [[1, 2, 3], [0, 0, 0]])
    np.testing.assert_array_equal(table.mass, [2.5, 0.0])
    np.testing.assert_array_equal(table.flags, [[0, 0], [1, 7]])
    np.testing.assert_array_equal(table.entities, [10, 11])
    with pytest.raises(ValueError, match="read-only"):
        table.entities[0] = 3
    assert table.row(11) == 1
    np.testing.assert_array_equal(table.column("mass"), table.mass)


def test_columns_are_views_that_systems_write_in_place(arena: Arena) -> None:
    table = Table(arena, COLUMNS)
    for entity in range(5):
        table.add(entity, position=(entity, 0, 0))
    table.position[:, 1] += 2.0
    table.position += np.float32(1)
    np.testing.assert_array_equal(table.position[:, 0], [1, 2, 3, 4, 5])
    np.testing.assert_array_equal(table.position[:, 1], [3] * 5)


def test_swap_remove_moves_last_row_into_the_hole(arena: Arena) -> None:
    table = Table(arena, COLUMNS)
    for entity in (5, 6, 7, 8):
        table.add(entity, position=(entity, entity, entity), mass=entity)
    table.remove(6)
    assert len(table) == 3 and 6 not in table
    np.testing.assert_array_equal(table.entities, [5, 8, 7])
    assert table.row(8) == 1 and table.row(7) == 2
    np.testing.assert_array_equal(table.position[1], [8, 8, 8])
    np.testing.assert_array_equal(table.mass, [5, 8, 7])
    table.remove(7)  # the last row: nothing moves
    np.testing.assert_array_equal(table.entities, [5, 8])
    table.remove(5)
    table.remove(8)
    assert len(table) == 0 and table.position.shape == (0, 3)


def test_growth_reallocates_from_the_arena_and_keeps_data(arena: Arena) -> None:
    before = arena.stats().bytes_in_use
    table = Table(arena, COLUMNS, capacity=2)
    small = arena.stats().bytes_in_use
    for entity in range(100):
        table.add(entity, position=(entity, -entity, 0.5), mass=entity * 2)
    assert table.capacity == 128
    assert arena.stats().bytes_in_use > small
    np.testing.assert_array_equal(table.position[:, 0], np.arange(100))
    np.testing.assert_array_equal(table.mass, np.arange(100) * 2)
    assert arena.handle_of(table.position) is not None  # the columns live in the arena
    table.free()
    assert arena.stats().bytes_in_use == before
    assert arena.leak_report() == []


def test_add_many_matches_one_by_one(arena: Arena) -> None:
    table = Table(arena, COLUMNS, capacity=3)
    table.add(100, mass=1)
    positions = np.arange(30, dtype=np.float32).reshape(10, 3)
    rows = table.add_many(np.arange(10), position=positions, flags=(1, 2))
    np.testing.assert_array_equal(rows, np.arange(1, 11))
    np.testing.assert_array_equal(table.position[1:], positions)
    np.testing.assert_array_equal(table.flags[1:], np.tile([1, 2], (10, 1)))
    np.testing.assert_array_equal(table.mass, [1] + [0] * 10)
    assert table.row(9) == 10 and len(table) == 11
    with pytest.raises(ValueError, match="already present or repeated"):
        table.add_many([3, 50])
    with pytest.raises(ValueError, match="repeated"):
        table.add_many([60, 60])
    assert len(table) == 11


def test_clear_keeps_storage(arena: Arena) -> None:
    table = Table(arena, COLUMNS, capacity=8)
    table.add_many(range(5))
    table.clear()
    assert len(table) == 0 and table.capacity == 8 and 3 not in table
    assert table.add(3) == 0


@pytest.mark.parametrize(
    ("call", "error", "message"),
    [
        (lambda t: t.add(1), ValueError, "entity 1 already has a row in table 'bodies'"),
        (lambda t: t.add(2, speed=1), KeyError, "no column 'speed'"),
        (lambda t: t.add(2, position=(1, 2)), ValueError, r"column 'position': expected float32"),
        (lambda t: t.add(2, mass="heavy"), ValueError, "column 'mass'"),
        (lambda t: t.remove(99), KeyError, "entity 99 has no row in table 'bodies'"),
        (lambda t: t.row(99), KeyError, "entity 99 has no row"),
        (lambda t: t.velocity, AttributeError, "no column 'velocity'"),
        (lambda t: t.column("velocity"), KeyError, "no column 'velocity'"),
    ],
)
def test_bad_calls_name_the_table_and_leave_it_unchanged(
    arena: Arena, call, error: type[Exception], message: str
) -> None:
    table = Table(arena, COLUMNS, name="bodies")
    table.add(1, position=(1, 1, 1))
    with pytest.raises(error, match=message):
        call(table)
    assert len(table) == 1 and table.row(1) == 0
    np.testing.assert_array_equal(table.position, [[1, 1, 1]])


@pytest.mark.parametrize(
    ("columns", "message"),
    [
        ({}, "at least one column"),
        ({"add": ((), np.float32)}, "column name 'add'"),
        ({"_hidden": ((), np.float32)}, "column name '_hidden'"),
        ({"name": ((), np.float32)}, "column name 'name'"),
        ({"bad name": ((), np.float32)}, "column name 'bad name'"),
        ({"x": ((0,), np.float32)}, "zero size"),
        ({"x": np.float32}, r"expected \(row_shape, dtype\)"),
        ({"x": ((3,), "not-a-dtype")}, r"expected \(row_shape, dtype\)"),
    ],
)
def test_bad_columns_are_refused(arena: Arena, columns, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        Table(arena, columns)


def test_capacity_must_be_positive(arena: Arena) -> None:
    with pytest.raises(ValueError, match="capacity must be >= 1"):
        Table(arena, COLUMNS, capacity=0)


def test_growth_failing_in_a_full_fixed_arena_leaves_the_table_intact() -> None:
    arena = Arena(4096, growable=False)
    table = Table(arena, {"v": ((4,), np.float32)}, capacity=16)
    table.add_many(range(16), v=np.ones((16, 4)))
    in_use = arena.stats().bytes_in_use
    with pytest.raises(MemoryError):
        table.add_many(range(16, 200))
    assert len(table) == 16 and table.capacity == 16
    assert arena.stats().bytes_in_use == in_use
    np.testing.assert_array_equal(table.v, np.ones((16, 4)))


operations = st.lists(
    st.tuples(st.sampled_from(["add", "remove"]), st.integers(0, 40), st.floats(-1e3, 1e3)),
    max_size=200,
)


@settings(max_examples=500 if LONG else 40, deadline=None)
@given(operations)
def test_table_matches_a_dict_model(ops: list[tuple[str, int, float]]) -> None:
    arena = Arena(1 << 14, growable=True)
    table = Table(arena, {"value": ((2,), np.float64)}, capacity=1)
    model: dict[int, float] = {}
    for op, entity, value in ops:
        if op == "add" and entity not in model:
            table.add(entity, value=(value, -value))
            model[entity] = value
        elif op == "remove" and entity in model:
            table.remove(entity)
            del model[entity]
    assert len(table) == len(model)
    assert sorted(table.entities.tolist()) == sorted(model)
    for entity, value in model.items():
        row = table.row(entity)
        assert table.entities[row] == entity
        assert tuple(table.value[row]) == (value, -value)


def test_a_freed_table_is_empty_frees_once_and_allocates_afresh_when_used(arena: Arena) -> None:
    before = arena.stats().bytes_in_use
    table = Table(arena, COLUMNS, capacity=4)
    table.add(1, mass=2)
    table.free()
    table.free()  # a second free gives nothing back twice
    assert len(table) == 0 and 1 not in table and arena.stats().bytes_in_use == before
    assert table.add(7, mass=3) == 0
    table.add_many([8, 9], mass=[4, 5])
    np.testing.assert_array_equal(table.mass, [3, 4, 5])
    np.testing.assert_array_equal(table.entities, [7, 8, 9])
    arena.check()


def test_removing_while_iterating_a_taken_entities_view_visits_each_entity_once(
    arena: Arena,
) -> None:
    table = Table(arena, COLUMNS, capacity=4)
    table.add_many(list(range(20)), mass=np.arange(20))
    seen = []
    for entity in table.entities:  # the view taken before the loop
        seen.append(int(entity))
        if entity % 3:
            table.remove(int(entity))
    assert sorted(seen) == list(range(20))
    assert sorted(table.entities.tolist()) == list(range(0, 20, 3))
    for entity in table.entities.tolist():
        assert table.mass[table.row(entity)] == entity


# assignment to a column, and views kept too long ---------------------------------------------


def test_augmented_assignment_moves_the_live_rows_over_frames_with_rows_added_and_removed(
    arena: Arena,
) -> None:
    """The idiom the docs teach, ``table.position += table.velocity * dt``, run as a system would
    over many frames while rows come and go and the table grows, against a dict of floats."""
    table = Table(arena, {"position": ((3,), np.float32), "velocity": ((3,), np.float32)},
                  capacity=2, name="bodies")
    model: dict[int, list[float]] = {}
    speeds: dict[int, list[float]] = {}
    dt = np.float32(0.5)
    next_entity = 0
    rng = np.random.default_rng(3)
    for frame in range(40):
        count = int(rng.integers(0, 4))  # new bodies, past the capacity now and then
        velocities = rng.integers(-4, 5, (count, 3)).astype(float)
        entities = list(range(next_entity, next_entity + count))
        if count == 1:
            table.add(entities[0], position=(frame, 0, 0), velocity=velocities[0])
        elif count:
            table.add_many(entities, position=(frame, 0, 0), velocity=velocities)
        for entity, velocity in zip(entities, velocities.tolist(), strict=True):
            model[entity], speeds[entity] = [float(frame), 0.0, 0.0], velocity
        next_entity += count
        if model and frame % 3 == 0:  # a body leaves
            gone = sorted(model)[int(rng.integers(0, len(model)))]
            table.remove(gone)
            del model[gone], speeds[gone]
        table.position += table.velocity * dt  # the system
        for entity, position in model.items():
            for axis in range(3):
                position[axis] += speeds[entity][axis] * 0.5
        assert len(table.position) == len(model)
        for entity, position in model.items():
            assert table.position[table.row(entity)].tolist() == position, (frame, entity)
    assert table.capacity > 2 and len(model) > 10


def test_assigning_a_column_writes_its_live_rows_in_place(arena: Arena) -> None:
    table = Table(arena, COLUMNS, capacity=8, name="bodies")
    table.add_many([1, 2, 3], mass=[1, 2, 3])
    table.position = (1, 2, 3)  # broadcasts to every live row
    table.mass = table.mass * 10
    table.add(4)  # a row added afterwards is a normal row of the column
    np.testing.assert_array_equal(table.position, [[1, 2, 3]] * 3 + [[0, 0, 0]])
    np.testing.assert_array_equal(table.mass, [10, 20, 30, 0])
    table.mass += 1
    np.testing.assert_array_equal(table.mass, [11, 21, 31, 1])
    with pytest.raises(ValueError, match=r"table 'bodies', column 'position': cannot assign"):
        table.position = np.zeros((3, 3))
    kept = table.mass
    table.remove(2)
    with pytest.raises(ValueError, match=r"view of 4 rows taken before rows were added or"):
        table.mass = kept
    with pytest.raises(AttributeError, match=r"no column 'postion' \(columns: position, mass"):
        table.postion = (0, 0, 0)
    with pytest.raises(AttributeError):
        table.entities = np.zeros(3)
    np.testing.assert_array_equal(table.mass, [11, 1, 31])


def test_a_view_kept_across_growth_is_stale_instead_of_reading_freed_memory(arena: Arena) -> None:
    table = Table(arena, {"value": ((), np.float64)}, capacity=4, name="bodies")
    table.add_many([0, 1, 2, 3], value=[1, 2, 3, 4])
    kept, kept_entities, kept_slice = table.value, table.entities, table.value[1:3]
    copied = table.value.copy()
    table.add(4, value=5)  # grows: the old block goes back to the arena...
    other = Table(arena, {"junk": ((), np.float64)}, capacity=4, name="other")
    other.add_many([9, 9 + 1, 9 + 2, 9 + 3], junk=[-7, -7, -7, -7])  # ...and is handed out again
    plain = np.asarray(kept)  # an unchecked view: what a plain numpy view would read now
    assert any(np.shares_memory(plain, np.asarray(a)) for a in (other.junk, other.entities))
    assert plain.tolist() != [1, 2, 3, 4]
    message = (r"table 'bodies': this view of 'value' was taken before the table grew from 4 "
               r"to 8 rows, which gave its memory back to the arena; take table.value afresh")
    for use in (
        lambda: kept + 1, lambda: kept[0], lambda: kept.sum(), lambda: np.sum(kept),
        lambda: np.concatenate([kept, kept]), lambda: kept_slice * 2,
        lambda: kept.__setitem__(0, 3.0), lambda: np.add(1, 1, out=kept[:1]),
        lambda: kept.copy(), lambda: kept.tolist(), lambda: kept.astype(np.float32),
        lambda: kept.fill(0), lambda: list(kept), lambda: kept_slice.item(0),
    ):
        with pytest.raises(StaleColumnError, match=message):
            use()
    with pytest.raises(StaleColumnError, match="this view of 'entities'"):
        list(kept_entities)
    with pytest.raises(StaleColumnError):
        table.value = kept
    assert "stale view of column 'value' of table 'bodies'" in repr(kept)
    np.testing.assert_array_equal(copied, [1, 2, 3, 4])  # a copy is the caller's own
    np.testing.assert_array_equal(table.value, [1, 2, 3, 4, 5])  # a fresh view is fine
    fresh = table.value
    table.free()
    with pytest.raises(StaleColumnError, match="taken before the table was freed"):
        fresh.max()


class _Point(TableRow):
    """A component of one column, ``x``, held by ``owner`` once adopted."""

    def __init__(self, x: float) -> None:
        self._values = {"x": np.float32(x)}
        self.owner: Table | None = None
        self.entity: int | None = None

    def _table(self) -> Table | None:
        return self.owner


def test_a_table_row_component_reads_and_writes_where_its_values_live(arena) -> None:
    """Own values before adoption; its row after, also once other rows were removed (the
    swap-remove moves rows) and when the column is written through the table."""
    table = Table(arena, {"x": ((), np.float32)})
    points = [_Point(float(i)) for i in range(5)]
    points[2]._set("x", 20.0)
    assert points[2]._live("x") == 20.0 and len(table) == 0
    for entity, point in enumerate(points):
        table.add(entity, x=point._live("x"))
        point.owner, point.entity = table, entity
    table.remove(0)
    table.remove(1)
    table.x += 1.0
    points[4]._set("x", 40.0)
    assert [float(p._live("x")) for p in points[2:]] == [21.0, 4.0, 40.0]
    assert sorted(table.x.tolist()) == [4.0, 21.0, 40.0]
