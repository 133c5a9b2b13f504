"""Triangulation (concave polygons, by ear clipping) and vertex de-duplication."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from sinewy.fbx.geometry import deduplicate, triangulate


def polygon_area(points: np.ndarray) -> float:
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def check_triangulation(points2d: np.ndarray, lift=lambda p: np.c_[p, np.zeros(len(p))]) -> None:
    corners = lift(points2d)
    tris, faces = triangulate(corners, np.array([0]), np.array([len(points2d)]))
    assert tris.shape == (len(points2d) - 2, 3) and (faces == 0).all()
    total = 0.0
    for a, b, c in tris:
        area = polygon_area(points2d[[a, b, c]])
        assert area > 0, "every triangle keeps the polygon's winding and is not degenerate"
        total += area
        centroid = points2d[[a, b, c]].mean(axis=0)
        assert point_in_polygon(centroid, points2d), "a triangle lies outside the polygon"
    assert total == pytest.approx(polygon_area(points2d))


def point_in_polygon(p: np.ndarray, poly: np.ndarray) -> bool:
    inside = False
    for i in range(len(poly)):
        a, b = poly[i], poly[i - 1]
        if (a[1] > p[1]) != (b[1] > p[1]):
            x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
            inside ^= p[0] < x
    return inside


CONCAVE = {
    "dart quad, reflex at 1": np.array([[0, 0], [1, 0.4], [2, 0], [1, 2.0]]),
    "dart quad, reflex at 0": np.array([[1, 0.4], [2, 0], [1, 2.0], [0, 0]]),
    "L hexagon": np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]),
    "star": np.array([[np.cos(a) * r, np.sin(a) * r] for a, r in
                      zip(np.linspace(0, 2 * np.pi, 10, endpoint=False), [2, 0.7] * 5,
                          strict=True)]),
    "comb": np.array([[0, 0], [5, 0], [5, 3], [4, 3], [4, 1], [3, 1], [3, 3], [2, 3], [2, 1],
                      [1, 1], [1, 3], [0, 3]]),
}


@pytest.mark.parametrize("name", list(CONCAVE))
def test_concave_polygons_are_triangulated_inside(name: str) -> None:
    check_triangulation(CONCAVE[name].astype(np.float64))


def test_tilted_and_reversed_polygons() -> None:
    """Polygons in any plane: projected along their own normal, winding kept in 3D."""
    comb = CONCAVE["comb"].astype(np.float64)
    rotation = np.linalg.qr(np.random.default_rng(3).normal(size=(3, 3)))[0]
    corners = np.c_[comb, np.zeros(len(comb))] @ rotation.T
    normal = rotation[:, 2]
    for points in (corners, corners[::-1].copy()):
        tris, _ = triangulate(points, np.array([0]), np.array([len(points)]))
        poly_normal = np.cross(points, np.roll(points, -1, axis=0)).sum(axis=0)
        for a, b, c in tris:
            n = np.cross(points[b] - points[a], points[c] - points[a])
            assert np.dot(n, poly_normal) > 0
        assert abs(np.dot(poly_normal, normal)) > 0


def test_mixed_faces_keep_face_order_and_skip_lines() -> None:
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    tri = square[:3]
    line = square[:2]
    pentagon = np.array([[0, 0, 0], [2, 0, 0], [2, 2, 0], [1, 1, 0], [0, 2, 0]], float)
    corners = np.concatenate([pentagon, line, square, tri])
    first = np.array([0, 5, 7, 11])
    size = np.array([5, 2, 4, 3])
    tris, faces = triangulate(corners, first, size)
    assert faces.tolist() == [0, 0, 0, 2, 2, 3]
    for (a, b, c), f in zip(tris, faces, strict=True):
        assert first[f] <= min(a, b, c) and max(a, b, c) < first[f] + size[f]


def test_deduplicate_merges_equal_corners_in_first_use_order() -> None:
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0], [1, 0, 0], [0, 0, -0.0]], np.float32)
    normals = np.array([[0, 1, 0]] * 4 + [[0, 1, 0]], np.float32)
    joints = np.array([[0], [0], [0], [1], [0]], np.int32)
    first, vertex = deduplicate(positions, normals, joints)
    assert vertex.tolist() == [0, 1, 0, 2, 0]
    assert first.tolist() == [0, 1, 3]
    np.testing.assert_array_equal(positions[first][vertex], positions + 0.0)


def test_deduplicate_empty() -> None:
    first, vertex = deduplicate(np.zeros((0, 3), np.float32))
    assert len(first) == 0 and len(vertex) == 0


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0.0, 1.0), st.floats(0.2, 3.0)), min_size=5, max_size=24,
                unique_by=lambda p: round(p[0], 3)))
def test_random_star_shaped_polygons(points: list[tuple[float, float]]) -> None:
    """Star-shaped polygons (sorted angles around the origin with gaps below a half turn, random
    radii) are simple, counter-clockwise and often very concave."""
    angles = sorted(2 * np.pi * a for a, _ in points)
    gaps = np.diff([*angles, angles[0] + 2 * np.pi])
    assume(gaps.min() > 1e-3 and gaps.max() < 0.9 * np.pi)
    radii = [r for _, r in points]
    polygon = np.array([[r * np.cos(a), r * np.sin(a)] for a, r in zip(angles, radii,
                                                                        strict=True)])
    check_triangulation(polygon)
