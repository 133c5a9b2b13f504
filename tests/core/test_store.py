"""core.store: one Store binds a table-backed component type to its rows; Watch sees changes."""

from __future__ import annotations

import numpy as np
import pytest
from sinewy.core import App
from sinewy.core.alloc import Arena
from sinewy.core.columns import Join, Table, TableRow
from sinewy.core.store import Store, Watch


class Point(TableRow):
    def __init__(self, x: float, speed: float = 0.0) -> None:
        self._values = {"x": np.float32(x), "speed": np.float32(speed)}

    @property
    def x(self) -> float:
        return float(self._live("x"))

    @x.setter
    def x(self, value: float) -> None:
        self._set("x", np.float32(value))


class Points(Store):
    kind = Point
    interpolated = ("x",)

    def __init__(self, app: App) -> None:
        super().__init__(app.world)
        columns = {"x": ((), np.float32), "speed": ((), np.float32),
                   "previous_x": ((), np.float32), "latest_x": ((), np.float32)}
        self.table = Table(Arena(1 << 16), columns, capacity=2, name="points")


def test_sync_adopts_and_copies_back_over_many_frames() -> None:
    app = App(headless=True)
    points = Points(app)
    made: dict[int, Point] = {}
    expected: dict[int, float] = {}  # the plain model: entity -> x
    rng = np.random.default_rng(7)
    with app.use_world():
        assert points.sync() is True and not len(points)  # the first look
        assert not points.sync()
        for frame in range(80):
            if made and rng.random() < 0.4:
                entity = int(rng.choice(list(made)))
                point = made.pop(entity)
                app.despawn(entity)
                assert points.sync()
                assert point.entity is None and point._row_table is None
                assert point.x == pytest.approx(expected.pop(entity))  # copied back
                point.x = -1.0  # its own value now: the table does not see it
                assert entity not in points.table
            else:
                point = Point(frame)
                entity = app.spawn(point)
                made[entity], expected[entity] = point, float(frame)
                assert points.sync() and point.entity == entity
            assert not points.sync()  # nothing changed since
            for entity, point in made.items():  # writes go to the row, reads come from it
                expected[entity] += 0.5
                point.x = expected[entity]
            table = points.table
            assert sorted(table.entities.tolist()) == sorted(made)
            for entity, point in made.items():
                assert table.x[table.row(entity)] == pytest.approx(expected[entity])
                assert point.x == pytest.approx(expected[entity])


def test_one_component_on_two_entities_is_refused_and_retried() -> None:
    app = App(headless=True)
    points = Points(app)
    shared = Point(1.0)
    first, second = app.spawn(shared), app.spawn(shared)
    with app.use_world():
        with pytest.raises(ValueError, match=rf"entity {second}: this Point is already the "
                                             rf"component of entity {first}"):
            points.sync()
        app.despawn(first)
        assert points.sync()  # tried again: the second entity takes it now
        assert shared.entity == second and list(points.table.entities) == [second]


def test_end_step_keeps_the_last_two_steps() -> None:
    app = App(headless=True)
    points = Points(app)
    point = Point(2.0)
    app.spawn(point)
    with app.use_world():
        points.sync()
        table = points.table
        history = [2.0]
        for step in range(5):
            point.x = 10.0 * (step + 1)
            points.end_step()
            history.append(10.0 * (step + 1))
            assert table.latest_x[0] == history[-1]
            assert table.previous_x[0] == history[-2]


def test_watch_compares_content_not_the_identity_of_esper_lists() -> None:
    watch = Watch(Point)
    shared: list[tuple[int, object]] = [(1, "a")]
    watch.current = lambda: shared  # one list object mutated in place (esper might do so)
    assert watch.changed()
    assert not watch.changed()
    shared.append((2, "b"))
    assert watch.changed()
    shared[0] = (1, "c")  # another component on the same entity
    assert watch.changed()
    assert not watch.changed([(1, "c"), (2, "b")])  # an equal list made anew is no change


def test_rows_of_matches_brute_force() -> None:
    table = Table(Arena(1 << 16), {"x": ((), np.float32)}, capacity=4, name="t")
    rng = np.random.default_rng(3)
    present: list[int] = []
    for _ in range(200):
        entity = int(rng.integers(0, 50))
        if entity in present:
            table.remove(entity)
            present.remove(entity)
        else:
            table.add(entity)
            present.append(entity)
        asked = rng.integers(-3, 55, size=8)
        rows = table.rows_of(asked)
        brute = [next((r for r, e in enumerate(table.entities) if e == a), -1) for a in asked]
        assert rows.tolist() == brute


def test_join_follows_both_tables_over_many_changes() -> None:
    arena = Arena(1 << 18)
    left = Table(arena, {"x": ((), np.float32)}, capacity=2, name="left")
    right = Table(arena, {"y": ((), np.float32)}, capacity=2, name="right")
    join = Join(left, right)
    rng = np.random.default_rng(11)
    for _ in range(300):
        table = left if rng.random() < 0.5 else right
        entity = int(rng.integers(0, 30))
        if entity in table:  # a remove then an add keeps the length: only the rows tell
            table.remove(entity)
            other = int(rng.integers(30, 40))
            if other not in table:
                table.add(other)
        else:
            table.add(entity)
        ours, theirs = join.rows()
        brute = [(r, right.entities.tolist().index(e)) for r, e in enumerate(left.entities)
                 if e in right.entities.tolist()]
        assert list(zip(ours.tolist(), theirs.tolist(), strict=True)) == brute
