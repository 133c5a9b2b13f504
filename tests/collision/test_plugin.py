"""The plugin is found through its entry point and joins the default plugin set."""

from __future__ import annotations

from importlib.metadata import entry_points

from sinewy.collision.colliders import Collisions
from sinewy.collision.debug import CollisionDebug
from sinewy.collision.plugin import CollisionPlugin
from sinewy.core.app import App, Stage
from sinewy.core.plugin import DefaultPlugins


def test_entry_point_and_default_set() -> None:
    (point,) = [p for p in entry_points(group="sinewy.plugins") if p.name == "collision"]
    assert point.load() is CollisionPlugin
    app = App([DefaultPlugins()], headless=True)
    assert isinstance(app.plugin("collision"), CollisionPlugin)
    app.build()
    assert app.has_resource(Collisions) and app.has_resource(CollisionDebug)
    assert [s.__name__ for s in app.systems(Stage.COLLISION)] == ["collision_system",
                                                                  "mesh_collision_system"]
    assert app.plugin("collision").distribution == "sinewy-collision"
