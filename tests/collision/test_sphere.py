"""Bounding spheres against an exhaustive reference, known shapes, the per-model cache."""

from __future__ import annotations

import itertools
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sinewy.collision import sphere as sphere_module
from sinewy.collision.sphere import SphereError, bounding_sphere, model_sphere


def exhaustive_sphere(points: np.ndarray) -> float:
    """Radius of the minimal enclosing sphere by brute force: the smallest of the spheres
    circumscribing 1 to 4 of the points (centre by least squares in their affine hull) that
    encloses every point."""
    p = points.astype(np.float64)
    best = np.inf
    for size in range(1, min(len(p), 4) + 1):
        for subset in itertools.combinations(range(len(p)), size):
            q = p[list(subset)]
            edges = q[1:] - q[0]
            if size == 1:
                centre = q[0]
            else:  # |c - q_k|^2 equal for all k: 2 e_k . x = |e_k|^2, x in the span of e
                coeff = np.linalg.lstsq(2 * edges @ edges.T, (edges * edges).sum(1), rcond=None)[0]
                centre = q[0] + coeff @ edges
            radii = np.linalg.norm(q - centre, axis=1)
            if np.ptp(radii) > 1e-9 * max(radii.max(), 1e-12):
                continue  # degenerate subset: no sphere through all of them
            radius = np.linalg.norm(p - centre, axis=1).max()
            if radius <= radii.max() * (1 + 1e-9) + 1e-12:
                best = min(best, radii.max())
    return best


def encloses(points: np.ndarray, centre: np.ndarray, radius: float) -> bool:
    d = np.linalg.norm(points.astype(np.float64) - centre.astype(np.float64), axis=1)
    return bool(d.max() <= radius)


coordinates = st.floats(-100, 100, allow_nan=False, width=32)


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(coordinates, coordinates, coordinates), min_size=1, max_size=8))
def test_matches_the_exhaustive_minimal_sphere(points: list[tuple[float, float, float]]) -> None:
    p = np.array(points, np.float32)
    centre, radius = bounding_sphere(p)
    assert centre.dtype == np.float32
    assert encloses(p, centre, radius)
    reference = exhaustive_sphere(p)
    scale = np.abs(p).max() + 1
    assert radius <= reference + 1e-6 * scale


def test_random_clouds_are_minimal_against_their_boundary_points() -> None:
    """A large cloud's sphere is the exhaustive sphere of the points on its surface (any
    smaller sphere of the whole would be smaller for them too)."""
    rng = np.random.default_rng(5)
    for shape in ("ball", "box", "gauss"):
        if shape == "ball":
            p = rng.normal(size=(20000, 3))
            p *= (rng.random(20000) ** (1 / 3) / np.linalg.norm(p, axis=1))[:, None]
        elif shape == "box":
            p = rng.uniform(-1, 1, (20000, 3)) * (3, 1, 0.5)
        else:
            p = rng.normal(size=(20000, 3)) * (1, 2, 3) + 7
        p = p.astype(np.float32)
        centre, radius = bounding_sphere(p)
        assert encloses(p, centre, radius)
        d = np.linalg.norm(p.astype(np.float64) - centre, axis=1)
        boundary = p[d >= radius * (1 - 1e-5)]
        assert 2 <= len(boundary) <= 12
        assert radius == pytest.approx(exhaustive_sphere(boundary), rel=2e-6)


@pytest.mark.parametrize(
    ("points", "radius"),
    [
        (np.array(list(itertools.product([0, 2], repeat=3))), np.sqrt(3)),  # cube corners
        (np.array([(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)]), np.sqrt(3)),  # tetrahedron
        (np.array([(0, 0, 0), (4, 0, 0), (1, 0, 0)]), 2.0),  # collinear
        (np.array([(np.cos(a), np.sin(a), 0) for a in np.linspace(0, 6, 12)]) * 3, 3.0),  # arc
        (np.array([(np.cos(a), 0, np.sin(a)) for a in np.arange(16) * np.pi / 8]) * 2, 2.0),
        (np.full((10, 3), 5.0), 0.0),  # one point, repeated
    ],
)
def test_known_shapes(points: np.ndarray, radius: float) -> None:
    centre, found = bounding_sphere(points)
    assert found == pytest.approx(radius, rel=1e-6, abs=1e-6)
    assert encloses(points, centre, found)


def test_a_sphere_model_is_not_its_box_corner_sphere() -> None:
    from sinewy.render.model import Model

    model = Model.sphere(radius=0.5)
    centre, radius = model_sphere(model)
    assert radius == pytest.approx(0.5, rel=1e-6)  # the box-corner sphere would be 0.866
    np.testing.assert_allclose(centre, 0, atol=1e-6)


def test_model_sphere_is_computed_once_per_model(monkeypatch: pytest.MonkeyPatch) -> None:
    from sinewy.render.model import Model

    calls = []
    real = sphere_module.bounding_sphere

    def counting(points, **kw):
        calls.append(len(points))
        return real(points, **kw)

    monkeypatch.setattr(sphere_module, "bounding_sphere", counting)
    cube = Model.cube(2.0)
    for _ in range(3):
        centre, radius = model_sphere(cube)
        centre[:] = 99  # a copy: the cache is not changed through it
    assert calls == [24]
    assert radius == pytest.approx(np.sqrt(3), rel=1e-6)
    assert model_sphere(cube)[0].tolist() == [0, 0, 0]
    model_sphere(Model.cube(2.0))  # another model: computed again
    assert calls == [24, 24]


def test_mesh_of_an_asset_and_plain_arrays() -> None:
    from sinewy.core.assets.model import Mesh

    positions = np.array([(0, 0, 0), (2, 0, 0), (0, 2, 0)], np.float32)
    mesh = Mesh("tri", 0, positions, positions, np.zeros((3, 2), np.float32),
                np.arange(3, dtype=np.uint16), np.zeros((1, 3), np.int32), ["m"],
                np.arange(3, dtype=np.uint32))
    assert model_sphere(mesh)[1] == pytest.approx(np.sqrt(2), rel=1e-6)
    assert model_sphere(positions)[1] == pytest.approx(np.sqrt(2), rel=1e-6)


@pytest.mark.parametrize(
    ("points", "message"),
    [
        (np.zeros((0, 3)), r"expected \(N, 3\) points with N >= 1"),
        (np.zeros((4, 2)), r"shape \(4, 2\)"),
        (np.array([(0, 0, 0), (1, np.nan, 0)]), "point 1 is"),
        (np.array([(0, 0, np.inf)]), "point 0 is"),
        (np.array([(0, 0, 0), (1e39, 0, 0)]), r"point 1 is \[1e\+39, 0.0, 0.0\], expected finite "
                                              r"numbers within float32's range"),
    ],
)
def test_bad_points(points: np.ndarray, message: str) -> None:
    with pytest.raises(SphereError, match=message):
        bounding_sphere(points)


def degenerate_sets(rng: np.random.Generator, n: int) -> dict[str, np.ndarray]:
    """Float64 point sets that starved the rounds of growth: tiny magnitudes, spreads of 1e-9
    or less of the offset, points on one sphere, one line, one point."""
    directions = rng.normal(size=(n, 3))
    on_sphere = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    return {
        "tiny": rng.normal(size=(n, 3)) * 1e-155,
        "tiny-offset": 1e-150 + rng.normal(size=(n, 3)) * 1e-160,
        "spread-1e-9": 1.0 + rng.normal(size=(n, 3)) * 1e-9,
        "spread-1e-12-far": 1e6 + rng.normal(size=(n, 3)) * 1e-6,
        "cospherical": on_sphere * 3.0 + 7.0,
        "cospherical-tiny": on_sphere * 1e-150,
        "collinear": np.outer(rng.uniform(-1, 1, n), [1.0, 2.0, 3.0]) * 1e-140,
        "one-point": np.full((n, 3), 1e-155),
    }


def test_degenerate_float64_sets_terminate_and_enclose() -> None:
    rng = np.random.default_rng(31)
    for n in (3, 9, 2000):
        for kind, points in degenerate_sets(rng, n).items():
            start = time.process_time()
            centre, radius = bounding_sphere(points)
            assert time.process_time() - start < 5.0, (kind, n)
            assert encloses(points.astype(np.float32), centre, radius), (kind, n)
            p32 = points.astype(np.float32)
            if n == 9 and np.ptp(p32, axis=0).max() > 0:  # small: against the brute force
                scale = float(np.abs(p32).max())
                assert radius <= exhaustive_sphere(p32) * (1 + 1e-5) + 1e-6 * scale, kind


def test_a_cloud_shifted_far_off_has_its_sphere_shifted() -> None:
    """The arithmetic runs at unit scale about the box centre: a cloud of 1e-3 at 1e6 (a
    relative spread of 1e-9) is no harder than at the origin."""
    rng = np.random.default_rng(32)
    cloud = rng.uniform(-1, 1, (300, 3))
    centre, radius = bounding_sphere(cloud)
    far = cloud * 1e-3 + 1e6  # float64: its float32 copy rounds to 1/16, the result's grain
    far_centre, far_radius = bounding_sphere(far)
    assert encloses(far.astype(np.float32), far_centre, far_radius)
    np.testing.assert_allclose(far_centre, centre * 1e-3 + 1e6, atol=0.07)
    assert far_radius <= radius * 1e-3 + 0.2


def test_the_rounds_are_bounded_with_a_sure_fallback(monkeypatch: pytest.MonkeyPatch) -> None:
    """A unit sphere's points and one at 1.05 between the 13 directions: the first core set
    misses it, so one round is not enough; cut to one round, the sphere is widened to it."""
    rng = np.random.default_rng(33)
    v = rng.normal(size=(5000, 3))
    outlier = np.array([0.2, 0.55, 0.81]) / np.linalg.norm([0.2, 0.55, 0.81]) * 1.05
    cloud = np.vstack([v / np.linalg.norm(v, axis=1, keepdims=True), outlier])
    rounds: list[int] = []
    real = sphere_module._welzl
    monkeypatch.setattr(sphere_module, "_welzl", lambda p: rounds.append(len(p)) or real(p))
    _, exact = bounding_sphere(cloud)
    assert len(rounds) > 2 and exact == pytest.approx(1.025, abs=1e-3)  # (1 + 1.05) / 2
    rounds.clear()
    monkeypatch.setattr(sphere_module, "_ROUNDS", 1)
    centre, radius = bounding_sphere(cloud)
    assert len(rounds) == 1
    assert encloses(cloud.astype(np.float32), centre, radius)
    assert exact < radius <= exact * 1.01
