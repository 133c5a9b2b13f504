"""Ray casts against an independent nearest-hit computation, one ray and many."""

from __future__ import annotations

import math

import numpy as np
import pytest
from collision_support import place
from sinewy.collision.colliders import Collider, ColliderError, Collisions
from sinewy.collision.raycast import RayIndex


def nearest_hit(origin, direction, centres, radii, allowed=None):
    """(index, distance) of the nearest sphere the ray enters, by projecting each centre on the
    ray; a sphere holding the origin is skipped. (-1, inf) for none."""
    d = np.asarray(direction, np.float64) / np.linalg.norm(direction)
    to_centre = np.asarray(centres, np.float64) - origin
    r2 = np.asarray(radii, np.float64) ** 2
    along = to_centre @ d
    miss2 = (to_centre**2).sum(1) - along**2
    candidates = ((to_centre**2).sum(1) > r2) & (miss2 <= r2) & (along >= 0)
    if allowed is not None:
        candidates &= allowed
    if not candidates.any():
        return -1, math.inf
    t = np.where(candidates, along - np.sqrt(np.maximum(r2 - miss2, 0)), np.inf)
    k = int(np.argmin(t))
    return k, float(t[k])


def test_ray_index_matches_the_reference_on_a_large_set() -> None:
    rng = np.random.default_rng(4)
    centres = rng.uniform(-20, 20, (3000, 3))
    radii = rng.uniform(0.05, 1.0, 3000)
    origins = rng.uniform(-25, 25, (300, 3))
    directions = rng.normal(size=(300, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    limit = np.where(np.arange(300) % 3 == 0, 8.0, np.inf)
    index, distance = RayIndex(centres, radii).cast(origins, directions, limit)
    hits = 0
    for ray in range(300):
        k, t = nearest_hit(origins[ray], directions[ray], centres, radii)
        if t > limit[ray]:
            k, t = -1, math.inf
        assert index[ray] == k, ray
        if k >= 0:
            hits += 1
            assert distance[ray] == pytest.approx(t, rel=1e-9, abs=1e-9)
    assert hits > 60


def test_the_ray_index_tests_far_fewer_than_all_pairs() -> None:
    rng = np.random.default_rng(8)
    centres = rng.uniform(0, 60, (10000, 3))
    index = RayIndex(centres, np.full(10000, 0.5))
    origins = rng.uniform(0, 60, (100, 3))
    directions = rng.normal(size=(100, 3))
    index.cast(origins, directions / np.linalg.norm(directions, axis=1, keepdims=True),
               np.full(100, np.inf))
    assert index.tests < 100 * 10000 / 4


def test_raycast_on_the_app_colliders(bodies_app) -> None:
    app, bodies, _ = bodies_app
    rng = np.random.default_rng(6)
    layers = []
    for _ in range(80):
        layer = int(1 << rng.integers(0, 2))
        e = app.spawn(Collider(float(rng.uniform(0.2, 0.8)), layer=layer))
        bodies.add(e, position=rng.uniform(-6, 6, 3))
        layers.append(layer)
    app.update()
    table = app.resource(Collisions).table
    centres, radii = table.position.astype(np.float64), table.radius.astype(np.float64)
    entities = table.entities
    layer_of = table.layer
    collisions = app.resource(Collisions)
    origins = rng.uniform(-8, 8, (60, 3))
    aims = centres[rng.integers(0, 80, 60)] + rng.normal(0, 0.6, (60, 3))
    directions = (aims - origins) * 3  # not unit: distances are in world units anyway
    hits = collisions.raycast_many(origins, directions)
    masked = collisions.raycast_many(origins, directions, 5.0, mask=2)
    for ray in range(60):
        k, t = nearest_hit(origins[ray], directions[ray], centres, radii)
        assert hits.entity[ray] == (entities[k] if k >= 0 else -1)
        one = collisions.raycast(origins[ray], directions[ray])
        if k < 0:
            assert one is None and not hits.hit[ray] and np.isnan(hits.point[ray]).all()
            continue
        unit = directions[ray] / np.linalg.norm(directions[ray])
        assert one.entity == entities[k] and one.distance == pytest.approx(t, rel=1e-6)
        assert one.point == pytest.approx(tuple(origins[ray] + unit * t), rel=1e-6, abs=1e-6)
        assert hits[ray] == one
        k, t = nearest_hit(origins[ray], directions[ray], centres, radii, (layer_of & 2) != 0)
        expected = entities[k] if k >= 0 and t <= 5.0 else -1
        assert masked.entity[ray] == expected
    assert hits.hit.sum() > 10 and (masked.entity >= 0).sum() > 3


def test_a_ray_from_inside_a_sphere_hits_the_next_one(bodies_app) -> None:
    app, bodies, _ = bodies_app
    place(app, bodies, 1.0, (0, 0, 0))
    outer = place(app, bodies, 0.5, (3, 0, 0))
    app.update()
    hit = app.resource(Collisions).raycast((0, 0, 0), (1, 0, 0))
    assert hit.entity == outer and hit.distance == pytest.approx(2.5)
    assert app.resource(Collisions).raycast((0, 0, 0), (1, 0, 0), 2.4) is None
    assert app.resource(Collisions).raycast((0, 0, 0), (-1, 0, 0)) is None


@pytest.mark.parametrize(
    ("origins", "directions", "limit", "message"),
    [
        ([(0, 0, 0)], [(0, 0, 0)], 1.0, r"ray 0: direction \[0.0, 0.0, 0.0\]: expected finite "
                                        "numbers, not all 0"),
        ([(0, 0, 0)], [(1e308, np.inf, 0)], 1.0, "ray 0: direction .*: expected finite"),
        ([(0, 0, 0), (1e200, 0, 0)], [(1, 0, 0), (-1, 0, 0)], 1.0,
         r"ray 1: origin \[1e\+200, 0.0, 0.0\]: expected finite numbers within float32's range "
         r"\(\|x\| <= 3.40282e\+38\), as collider positions are"),
        ([(0, 0, 0), (np.nan, 0, 0)], [(1, 0, 0), (1, 0, 0)], 1.0, "ray 1: origin"),
        ([(0, 0)], [(1, 0)], 1.0, r"expected two \(R, 3\) arrays"),
        ([(0, 0, 0)], [(1, 0, 0)], -1.0, "max_distance -1.0"),
    ],
)
def test_bad_rays(bodies_app, origins, directions, limit, message) -> None:
    app, _, _ = bodies_app
    app.update()
    with pytest.raises(ColliderError, match=message):
        app.resource(Collisions).raycast_many(origins, directions, limit)


def test_huge_and_tiny_directions_are_directions(bodies_app) -> None:
    """Only the direction of ``direction`` counts: 1e300 (whose square overflows) and 1e-320
    (whose square is 0) aim as well as 1."""
    app, bodies, _ = bodies_app
    target = place(app, bodies, 0.5, (3, 4, 0))
    app.update()
    collisions = app.resource(Collisions)
    for scale in (1.0, 1e300, 2.0**-1072, 2.0**1021):  # (3, 4) * 2**-1072 is about 1e-322
        hit = collisions.raycast((0, 0, 0), (3 * scale, 4 * scale, 0))
        assert hit is not None and hit.entity == target, scale
        assert hit.distance == pytest.approx(4.5) and hit.point == pytest.approx((2.7, 3.6, 0))
    hit = collisions.raycast((0, 0, 0), (0.6e-320, 0.8e-320, 0))  # subnormal: 11 bits
    assert hit.entity == target and hit.distance == pytest.approx(4.5, rel=1e-3)
    far = collisions.raycast((3e38, 4, 0), (-1, 0, 0))  # within float32's range: cast
    assert far is not None and far.entity == target
