"""App queries (query, single, get), despawning a hierarchy, bare-function plugins and the one
face of game imports, used as game code writes them, over many frames."""

from __future__ import annotations

import esper
import pytest
from sinewy.core import App, Stage
from sinewy.core.tree import TreeNode


class Position:
    def __init__(self, x: float) -> None:
        self.x = x


class Velocity:
    def __init__(self, dx: float) -> None:
        self.dx = dx


class Player:
    pass


class Node(TreeNode):
    """A hierarchy component; ``entity`` is set for some, as a store would (None for others)."""

    def __init__(self, entity: int | None = None) -> None:
        super().__init__()
        self.entity = entity


def test_query_single_and_get_over_many_frames() -> None:
    app = App(headless=True)
    moving = {app.spawn(Position(i), Velocity(1 + i)): (float(i), 1.0 + i) for i in range(5)}
    still = app.spawn(Position(100))
    hero = app.spawn(Position(-1), Player())
    expected = {entity: x for entity, (x, _) in moving.items()}

    def move(app: App) -> None:
        for entity, (position, velocity) in app.query(Position, Velocity):
            position.x += velocity.dx
            if position.x > 30:  # despawning while looping over a query is safe
                app.despawn(entity)

    app.add_system(move, Stage.UPDATE)
    for _ in range(20):
        app.update()
        for entity, (_, dx) in list(moving.items()):
            expected[entity] += dx
            if expected[entity] > 30:
                del moving[entity], expected[entity]
        found = {e: p.x for e, (p, _) in app.query(Position, Velocity)}
        assert found == pytest.approx(expected)
        assert {e for e, _ in app.query(Position)} == {*expected, still, hero}
        assert app.single(Player)[0] == hero
        assert sorted(app.entities()) == sorted({*expected, still, hero})
        assert app.get(still, Position).x == 100
    assert app.get(still, Velocity, None) is None
    with pytest.raises(KeyError, match=rf"entity {still} has no Velocity component"):
        app.get(still, Velocity)
    app.despawn(hero)
    assert app.get(hero, Position, "gone") == "gone"
    assert app.single(Player, None) is None
    with pytest.raises(LookupError, match=r"App.single\(Player\): expected one entity with it, "
                                          r"found 0"):
        app.single(Player)
    app.spawn(Player())
    app.spawn(Player())
    with pytest.raises(LookupError, match="found 2"):
        app.single(Player)
    with pytest.raises(TypeError, match="at least one component type"):
        app.query()


def test_despawning_a_root_despawns_its_descendants() -> None:
    app = App(headless=True)
    root, child, grandchild, other = Node(), Node(), Node(), Node()
    root.add_child(child)
    child.add_child(grandchild)
    root_entity = app.spawn(root, Position(0))
    child_entity = app.spawn(child)  # not bound: found through the world
    grandchild_entity = app.spawn(grandchild)
    grandchild.entity = grandchild_entity  # bound, as a Transform is
    other_entity = app.spawn(other)
    table = app.table("t", {"x": ((), "f4")})
    table.add(grandchild_entity)
    app.despawn(root_entity)
    with app.use_world():
        assert sorted(esper.get_entities()) == [other_entity]
    assert grandchild_entity not in table  # and from the tables
    with pytest.raises(KeyError, match=f"no entity {child_entity}"):
        app.despawn(child_entity)


def test_a_bare_function_is_a_build_only_plugin() -> None:
    built: list[str] = []

    def scoring(app: App) -> None:
        built.append("scoring")
        app.add_system(lambda app: built.append("step"), Stage.UPDATE)

    app = App(headless=True)
    app.add_plugin(scoring)
    app.add_plugin(scoring)  # the same function again: one plugin
    app.run(frames=3)
    assert built == ["scoring", "step", "step", "step"]
    assert [p.name for p in app.plugins][-1].endswith("scoring")
    with pytest.raises(TypeError, match="cannot be called as f\\(app\\)"):
        App().add_plugin(lambda: None)


def test_game_names_come_from_sinewy_core() -> None:
    import sinewy.core as face
    from sinewy.core import app, columns, plugin, store

    for name, home in [("App", app), ("Stage", app), ("Order", app), ("OnEnter", app),
                       ("DespawnOnExit", app), ("in_state", app), ("Plugin", plugin),
                       ("hookimpl", plugin), ("DefaultPlugins", plugin), ("Table", columns),
                       ("Store", store)]:
        assert getattr(face, name) is getattr(home, name)
