"""Transforms: vectorised world matrices equal a per-node reference; parenting, deletion,
interpolation and bad values."""

from __future__ import annotations

import numpy as np
import pytest
from sinewy.core.app import App
from sinewy.core.math import quat_from_axis_angle, trs_compose
from sinewy.render.plugin import RenderPlugin
from sinewy.render.transform import Transform, TransformError, Transforms


def _app() -> App:
    app = App(plugins=[RenderPlugin()], headless=True)
    app.build()  # the Transforms resource; no GL needed for world matrices
    return app


def _random_forest(app: App, rng: np.random.Generator, count: int, depth: int) -> list[Transform]:
    transforms: list[Transform] = []
    levels: list[list[Transform]] = [[] for _ in range(depth)]
    for i in range(count):
        axis = rng.normal(size=3).astype(np.float32)
        axis /= np.linalg.norm(axis)
        transform = Transform(
            rng.uniform(-2, 2, 3), quat_from_axis_angle(axis, np.float32(rng.uniform(-3, 3))),
            rng.uniform(0.5, 1.5, 3),
        )
        level = 0 if i < 3 else int(rng.integers(1, depth))
        while not levels[level - 1] and level > 0:
            level -= 1
        if level:
            parent = levels[level - 1][int(rng.integers(len(levels[level - 1])))]
            parent.add_child(transform)
        levels[level].append(transform)
        transforms.append(transform)
    rng.shuffle(transforms)  # entity order unrelated to depth order
    for transform in transforms:
        app.spawn(transform)
    return transforms


def _reference_world(transform: Transform) -> np.ndarray:
    local = trs_compose(transform.position, transform.rotation, transform.scale).astype(np.float64)
    if transform.parent is None:
        return local
    return _reference_world(transform.parent) @ local


def test_world_matrices_match_per_node_reference() -> None:
    app = _app()
    transforms = _random_forest(app, np.random.default_rng(4), 300, 5)
    with app.use_world():
        app.resource(Transforms).update()
    for transform in transforms:
        np.testing.assert_allclose(transform.world, _reference_world(transform), atol=1e-4)


def test_reparenting_and_deleting_a_parent() -> None:
    """Despawning a parent takes its children's entities with it (App.despawn); a child detached
    first stays, at its own position again."""
    app = _app()
    parent, child, kept = (Transform(position=(1, 0, 0)), Transform(position=(0, 2, 0)),
                           Transform(position=(0, 0, 3)))
    parent.add_child(child)
    parent.add_child(kept)
    parent_entity, child_entity = app.spawn(parent), app.spawn(child)
    kept_entity = app.spawn(kept)
    store = app.resource(Transforms)
    with app.use_world():
        store.update()
        np.testing.assert_allclose(child.world[:3, 3], (1, 2, 0))
        parent.position = (5, 0, 0)
        store.update()
        np.testing.assert_allclose(child.world[:3, 3], (5, 2, 0))
        np.testing.assert_allclose(kept.world[:3, 3], (5, 0, 3))
        kept.detach()
    app.despawn(parent_entity)
    with app.use_world():
        store.update()
    assert len(store) == 1 and kept.parent is None
    assert app.entities() == [kept_entity] and child_entity not in app.entities()
    np.testing.assert_allclose(kept.world[:3, 3], (0, 0, 3))
    np.testing.assert_allclose(parent.position, (5, 0, 0))  # kept on the unbound transform


def test_interpolation_between_the_last_two_steps() -> None:
    app = _app()
    transform = Transform(position=(0, 0, 0))
    app.spawn(transform)
    store = app.resource(Transforms)
    with app.use_world():
        store.end_step()
        transform.position = (10, 0, 0)
        store.end_step()
        store.update(alpha=0.25)
        np.testing.assert_allclose(transform.world[:3, 3], (2.5, 0, 0), atol=1e-5)
        store.interpolate = False
        store.update(alpha=0.25)
        np.testing.assert_allclose(transform.world[:3, 3], (10, 0, 0))


def test_hierarchy_with_a_transform_outside_the_world_is_an_error() -> None:
    app = _app()
    root, orphan = Transform(), Transform()
    root.add_child(orphan)
    app.spawn(root)
    with app.use_world(), pytest.raises(TransformError, match="not the component of any entity"):
        app.resource(Transforms).update()


def test_bad_values_are_named() -> None:
    with pytest.raises(TransformError, match=r"position = .*expected 3 finite numbers"):
        Transform(position=(0, 1))
    transform = Transform()
    with pytest.raises(TransformError, match="non-zero quaternion"):
        transform.rotation = (0, 0, 0, 0)
    with pytest.raises(TransformError, match="finite"):
        transform.scale = (1, np.nan, 1)
    transform.rotation = (0, 0, 0, 2)
    np.testing.assert_allclose(transform.rotation, (0, 0, 0, 1))  # normalised


def test_one_transform_on_two_entities_is_refused() -> None:
    app = _app()
    shared = Transform()
    app.spawn(shared)
    app.spawn(shared)
    with app.use_world(), pytest.raises(TransformError, match="already the component"):
        app.resource(Transforms).update()


def test_reading_outside_the_apps_world_is_refused() -> None:
    app = _app()
    app.spawn(Transform())
    with pytest.raises(RuntimeError, match=r"inside `with app\.use_world"):
        app.resource(Transforms).update()


def test_child_of_a_transform_outside_the_world_is_an_error() -> None:
    app = _app()
    root, child = Transform(), Transform()
    root.add_child(child)
    entity = app.spawn(child)  # the parent was never added to an entity
    with app.use_world(), pytest.raises(TransformError, match=f"entity {entity} has a parent"):
        app.resource(Transforms).update()


def test_the_constructor_checks_and_normalises_rotation_like_the_setter() -> None:
    with pytest.raises(TransformError, match=r"Transform.rotation = .*non-zero quaternion"):
        Transform(rotation=(0, 0, 0, 0))
    quarter_turn = Transform(rotation=(0, 0, 1, 1))  # 90 degrees about Z, not unit length
    np.testing.assert_allclose(quarter_turn.rotation, (0, 0, 2**-0.5, 2**-0.5), rtol=1e-6)
