"""Bad input: each error names the entity and what was expected."""

from __future__ import annotations

import esper
import numpy as np
import pytest
from sinewy.collision import _render
from sinewy.collision.colliders import Collider, ColliderError, Collisions
from sinewy.collision.plugin import CollisionPlugin
from sinewy.core.app import App


@pytest.mark.parametrize("radius", [-1.0, float("nan"), float("inf")])
def test_a_bad_radius_names_the_entity(bodies_app, radius: float) -> None:
    app, bodies, _ = bodies_app
    good = app.spawn(Collider(1.0))
    bad = app.spawn(Collider(radius))
    bodies.add(good)
    bodies.add(bad)
    with pytest.raises(ColliderError, match=rf"entity {bad}: Collider radius {radius!r}: "
                                            "expected a finite number >= 0"):
        app.update()
    assert bad != good


def test_a_bad_radius_set_later_or_written_into_the_column(bodies_app) -> None:
    app, bodies, _ = bodies_app
    colliders = [Collider(1.0) for _ in range(3)]
    entities = [app.spawn(c) for c in colliders]
    for e in entities:
        bodies.add(e)
    app.update()
    with pytest.raises(ColliderError, match=rf"entity {entities[1]}: Collider radius -2.0"):
        colliders[1].radius = -2
    with pytest.raises(ColliderError, match="expected a number"):
        colliders[1].radius = "big"
    table = app.resource(Collisions).table
    table.local_radius[table.row(entities[2])] = np.nan  # a vectorised write by game code
    with pytest.raises(ColliderError, match=rf"entity {entities[2]}: Collider radius nan"):
        app.update()


def test_a_collider_without_a_position_names_the_entity(bodies_app) -> None:
    app, bodies, _ = bodies_app
    placed = app.spawn(Collider(1.0))
    bodies.add(placed)
    lost = app.spawn(Collider(1.0))
    with pytest.raises(ColliderError, match=rf"entity {lost}: its Collider has no position: give "
                                            r"the entity a Transform .*followed: 'bodies'"):
        app.update()


def test_a_position_row_removed_later_names_the_entity(bodies_app) -> None:
    app, bodies, _ = bodies_app
    entities = [app.spawn(Collider(1.0)) for _ in range(3)]
    for e in entities:
        bodies.add(e)
    app.update()
    bodies.remove(entities[0])
    with pytest.raises(ColliderError, match=rf"entity {entities[0]}: its Collider has no "
                                            "position"):
        app.update()


def test_a_nan_position_names_the_entity(bodies_app) -> None:
    app, bodies, _ = bodies_app
    e = app.spawn(Collider(1.0))
    bodies.add(e, position=(0, np.nan, 0))
    with pytest.raises(ColliderError, match=rf"entity {e}: collider centre \[0.0, nan, 0.0\]"):
        app.update()


def test_a_transform_without_the_render_plugin_is_no_position() -> None:
    from sinewy.render.transform import Transform

    app = App([CollisionPlugin()], headless=True)
    e = app.spawn(Transform(), Collider(1.0))
    with pytest.raises(ColliderError, match=rf"entity {e}: its Collider has no position: give "
                                            r"the entity a Transform \(the render plugin is not "
                                            r"in the App\)"):
        app.update()


def test_no_radius_and_no_model() -> None:
    app = App([CollisionPlugin()], headless=True)
    e = app.spawn(Collider())
    with pytest.raises(ColliderError, match=rf"entity {e}: Collider\(\) has no radius, and no "
                                            "model"):
        app.update()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"layer": -1}, "Collider layer -1: expected an int of 32 bits"),
        ({"mask": 1 << 32}, "Collider mask 4294967296"),
        ({"layer": 1.5}, "Collider layer 1.5"),
        ({"center": (1, 2)}, r"Collider center \(1, 2\): expected 3 numbers"),
    ],
)
def test_bad_collider_values(kwargs: dict, message: str) -> None:
    with pytest.raises(ColliderError, match=message):
        Collider(1.0, **kwargs)


def test_one_collider_on_two_entities(bodies_app) -> None:
    app, bodies, _ = bodies_app
    shared = Collider(1.0)
    first = app.spawn(shared)
    second = app.spawn(shared)
    bodies.add(first)
    bodies.add(second)
    with pytest.raises(ColliderError, match=rf"entity {second}: this Collider is already the "
                                            rf"component of entity {first}"):
        app.update()


def test_follow_needs_a_position_column() -> None:
    app = App([CollisionPlugin()], headless=True)
    app.build()
    table = app.table("things", {"speed": ((), np.float32)})
    with pytest.raises(ColliderError, match="table 'things' has no column 'position' of 3 "
                                            r"floats \(it has \['speed'\]\)"):
        app.resource(Collisions).follow(table)


def test_without_render_installed(monkeypatch: pytest.MonkeyPatch) -> None:
    """What the package does where sinewy-render is missing: followed tables only (the fresh
    venv test installs it for real without render)."""
    for name in ("Transform", "Transforms", "GraphicsObject"):
        monkeypatch.setattr(_render, name, None)
    app = App([CollisionPlugin(debug=True)], headless=True)
    bodies = app.table("bodies", {"position": ((3,), np.float32)})
    app.build()
    app.resource(Collisions).follow(bodies)
    a, b = app.spawn(Collider(1.0)), app.spawn(Collider(1.0))
    bodies.add(a, position=(0, 0, 0))
    bodies.add(b, position=(1.5, 0, 0))
    app.update()
    assert app.resource(Collisions).pairs.tolist() == [[a, b]]
    with app.use_world():
        esper.add_component(app.spawn(), Collider())
    with pytest.raises(ColliderError, match=r"no radius, and no model"):
        app.update()


def test_a_huge_transform_scale_names_the_entity() -> None:
    """Radius 1 times a scale of 1e20 overflows float32 (the scale's square first): the
    broadphase raised 'cannot convert float NaN to integer'."""
    from sinewy.render.transform import Transform
    from test_hierarchy import transforms_app

    app = transforms_app()
    app.spawn(Transform((0, 0, 0)), Collider(1.0))
    huge = app.spawn(Transform((0, 0, 0), scale=1e20), Collider(1.0))
    with pytest.raises(ColliderError, match=rf"^entity {huge}: collider radius in the world inf "
                                            r"\(its radius 1.0 times its Transform's scale\): "
                                            "expected a finite float32$"):
        app.update()


def test_many_colliders_at_one_point_stop_at_the_pair_bound(bodies_app) -> None:
    """8000 colliders at one point are 32 million pairs: a clear error in bounded memory and
    time, not a MemoryError after gigabytes."""
    import time
    import tracemalloc

    from collision_support import place
    from sinewy.collision.broadphase import MAX_PAIRS, PairLimitError

    app, bodies, _ = bodies_app
    entities = [place(app, bodies, 1.0) for _ in range(8000)]
    tracemalloc.start()
    start = time.process_time()
    with pytest.raises(PairLimitError, match=rf"^collision: more than {MAX_PAIRS} overlapping "
                                             r"pairs among 8000 spheres, the most one frame"):
        app.update()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 200 << 20 and time.process_time() - start < 20
    for entity in entities[362:]:  # 362 at one point: 65341 pairs, within the bound
        bodies.remove(entity)
        app.despawn(entity)
    app.update()
    assert len(app.resource(Collisions).pairs) == 362 * 361 // 2 <= MAX_PAIRS
