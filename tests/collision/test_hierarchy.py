"""The sphere hierarchy along render Transforms: the pairs it finds, what it prunes."""

from __future__ import annotations

import esper
import numpy as np
import pytest
from collision_support import brute_overlaps
from sinewy.collision.colliders import Collider, Collisions
from sinewy.collision.plugin import CollisionPlugin
from sinewy.core.app import App
from sinewy.core.columns import Table
from sinewy.core.plugin import Plugin, hookimpl
from sinewy.render.transform import TRANSFORM_COLUMNS, Transform, Transforms


class TransformsOnly(Plugin):
    """Render's Transforms resource without a GL context (what the render plugin inserts)."""

    name = "transforms-only"

    @hookimpl
    def sinewy_build(self, app: App) -> None:
        app.insert_resource(Transforms(Table(app.arena, TRANSFORM_COLUMNS), world=app.world))


def transforms_app() -> App:
    return App([TransformsOnly(), CollisionPlugin()], headless=True)


def local_matrix(t: Transform) -> np.ndarray:
    """T @ R @ S from the transform's values, with a quaternion formula of its own."""
    x, y, z, w = (float(v) for v in t.rotation)
    rotation = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
    m = np.eye(4)
    m[:3, :3] = rotation * t.scale.astype(np.float64)
    m[:3, 3] = t.position
    return m


def world_matrix(t: Transform) -> np.ndarray:
    m = local_matrix(t)
    while t.parent is not None:
        t = t.parent
        m = local_matrix(t) @ m
    return m


def expected_pairs(app: App) -> set[tuple[int, int]]:
    """Brute force over every collider pair, without ancestor / descendant pairs."""
    with app.use_world():
        found = list(esper.get_components(Collider, Transform))
    entities, centres, radii = [], [], []
    for entity, (collider, transform) in found:
        m = world_matrix(transform)
        entities.append(entity)
        centres.append(m[:3, :3] @ collider.center + m[:3, 3])
        radii.append(collider.radius * np.linalg.norm(m[:3, :3], axis=0).max())
    pairs = brute_overlaps(entities, centres, radii)
    lineage = {}
    for entity, (_, transform) in found:
        node, above = transform.parent, set()
        while node is not None:
            above.add(node.entity)
            node = node.parent
        lineage[entity] = above
    return {(a, b) for a, b in pairs if a not in lineage[b] and b not in lineage[a]}


def random_forest(app: App, rng: np.random.Generator, count: int) -> list[Transform]:
    transforms: list[Transform] = []
    for _ in range(count):
        t = Transform(rng.uniform(-3, 3, 3), rng.normal(size=4), rng.uniform(0.5, 1.5, 3))
        if transforms and rng.random() < 0.7:
            transforms[int(rng.integers(len(transforms)))].add_child(t)
        if rng.random() < 0.8:  # some transforms carry no collider: their children skip them
            app.spawn(t, Collider(float(rng.uniform(0.1, 0.8)), center=rng.uniform(-0.3, 0.3, 3)))
        else:
            app.spawn(t)
        transforms.append(t)
    return transforms


def pairs_of(app: App) -> set[tuple[int, int]]:
    return {(int(a), int(b)) for a, b in app.resource(Collisions).pairs}


def test_pairs_match_brute_force_over_random_forests_as_they_move_and_change() -> None:
    app = transforms_app()
    rng = np.random.default_rng(21)
    transforms = random_forest(app, rng, 60)
    for frame in range(30):
        for t in transforms[:: 3]:
            t.position = t.position + rng.normal(0, 0.3, 3)
        if frame % 5 == 2:  # the hierarchy changes: a subtree moves elsewhere
            moved = transforms[int(rng.integers(1, len(transforms)))]
            moved.detach()
            if rng.random() < 0.5:
                candidates = [t for t in transforms if t is not moved and moved not in
                              _ancestors(t)]
                candidates[int(rng.integers(len(candidates)))].add_child(moved)
        if frame % 7 == 4:  # new colliders, and one removed
            transforms += random_forest(app, rng, 3)
            with app.use_world():
                victim = next(e for e, _ in esper.get_component(Collider))
                esper.remove_component(victim, Collider)
        app.update()
        assert pairs_of(app) == expected_pairs(app), frame
    assert len(pairs_of(app)) > 5


def _ancestors(t: Transform) -> list[Transform]:
    found = []
    while t.parent is not None:
        t = t.parent
        found.append(t)
    return found


def compound(app: App, x: float, children: int) -> int:
    parent = Transform((x, 0, 0))
    root = app.spawn(parent, Collider(0.2))
    for k in range(children):
        angle = 2 * np.pi * k / children
        child = Transform((2 * np.cos(angle), 2 * np.sin(angle), 0))
        parent.add_child(child)
        app.spawn(child, Collider(0.3))
    return root


def test_tests_go_down_only_where_the_parents_spheres_overlap() -> None:
    app = transforms_app()
    a = compound(app, 0.0, 10)
    b = compound(app, 20.0, 10)
    app.update()
    collisions = app.resource(Collisions)
    siblings = 2 * (10 * 9 // 2)  # each compound's children, pairwise: none overlap
    assert collisions.tests == collisions.broadphase.tests + siblings
    assert collisions.broadphase.tests <= 1  # two roots
    assert pairs_of(app) == set()
    far = collisions.tests
    with app.use_world():
        esper.component_for_entity(b, Transform).position = (4.5, 0, 0)  # subtree spheres meet
    app.update()
    assert pairs_of(app) == expected_pairs(app) != set()
    near = collisions.tests
    brute = 22 * 21 // 2
    assert far < near < brute
    with app.use_world():
        esper.component_for_entity(b, Transform).position = (30, 0, 0)
    app.update()
    assert collisions.tests == far and pairs_of(app) == set()
    assert a != b


def test_a_parent_sphere_encloses_its_children() -> None:
    app = transforms_app()
    rng = np.random.default_rng(5)
    random_forest(app, rng, 40)
    app.update()
    collisions = app.resource(Collisions)
    tree = collisions.hierarchy
    table = collisions.table
    rows = tree.rows
    from sinewy.collision.hierarchy import Spheres

    sub = tree.subtree(Spheres(table.position[rows], table.radius[rows], table.layer[rows],
                               table.mask[rows]))
    assert not tree.flat
    for node in range(len(rows)):
        ancestor = tree.parent[node]
        inner_c, inner_r = sub.centres[node], sub.radii[node]
        own_c, own_r = table.position[rows[node]], table.radius[rows[node]]
        assert np.linalg.norm(own_c - sub.centres[node]) + own_r <= sub.radii[node] * (1 + 1e-6)
        while ancestor >= 0:  # every ancestor's subtree sphere holds this node's
            gap = np.linalg.norm(inner_c - sub.centres[ancestor]) + inner_r
            assert gap <= sub.radii[ancestor] * (1 + 1e-6) + 1e-6
            ancestor = tree.parent[ancestor]


def test_a_collider_scaled_by_its_transform() -> None:
    app = transforms_app()
    parent = Transform((0, 0, 0), scale=(1, 3, 1))
    child = Transform((1, 0, 0), scale=2)
    parent.add_child(child)
    app.spawn(parent)
    entity = app.spawn(child, Collider(0.5, center=(0, 1, 0)))
    app.update()
    with app.use_world():
        centre, radius = esper.component_for_entity(entity, Collider).world_sphere
    assert centre.tolist() == pytest.approx([1, 6, 0])
    assert radius == pytest.approx(3.0)  # 0.5 * the largest axis scale, 2 * 3
