"""Triangulation (concave polygons: ear clipping, and a sweep for large ones) and vertex
de-duplication."""

from __future__ import annotations

import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from fbx_ascii import write_fbx
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from sinewy.core.assets import load_asset
from sinewy.fbx.convert import convert_file
from sinewy.offline.geometry import EAR_CLIP_MAX, FALLBACK_MAX, _sweep, deduplicate, triangulate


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


def assert_tiles(points2d: np.ndarray, tris: np.ndarray) -> None:
    """Independent check that ``tris`` triangulate the simple polygon ``points2d``: n - 2
    counter-clockwise triangles whose areas add up to the polygon's, with every polygon edge
    used once in its own direction and every other edge once in each direction (a consistently
    wound disc bounded by the polygon, so no overlap and no gap)."""
    n = len(points2d)
    assert tris.shape == (n - 2, 3)
    a, b, c = (points2d[tris[:, k]] for k in range(3))
    doubled = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    assert (doubled > 0).all(), "a triangle is flipped or degenerate"
    assert doubled.sum() / 2 == pytest.approx(polygon_area(points2d), rel=1e-9)
    edges = Counter(map(tuple, np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]],
                                               tris[:, [2, 0]]]).tolist()))
    for (u, v), count in edges.items():
        boundary = v == (u + 1) % n
        assert count == 1 and (boundary or edges[(v, u)] == 1), (u, v)
    assert all(edges[(i, (i + 1) % n)] == 1 for i in range(n))


def large_polygons(n: int) -> dict[str, np.ndarray]:
    """Counter-clockwise simple polygons with about ``n`` corners, of the shapes CAD and
    architecture exports have (round outlines, spiky and combed ones, spirals)."""
    angles = np.linspace(0, 2 * np.pi, n, endpoint=False)
    spikes = np.where(np.arange(n) % 2, 1.0, 0.6)
    radii = np.random.default_rng(7).uniform(0.2, 3.0, n)
    teeth = [(x, y) for i in range(n // 4 - 1) for x, y in
             ((i, 10), (i + 0.5, 10), (i + 0.5, 1), (i + 1, 1))]
    turns = np.linspace(0, 2 * np.pi * min(10, max(1, n // 400)), n // 2)
    outer = np.c_[(turns + 1) * np.cos(turns), (turns + 1) * np.sin(turns)]
    inner = np.c_[(turns + 0.5) * np.cos(turns), (turns + 0.5) * np.sin(turns)][::-1]
    shapes = {
        "circle": np.c_[np.cos(angles), np.sin(angles)],
        "star": np.c_[np.cos(angles) * spikes, np.sin(angles) * spikes],
        "random star": np.c_[np.cos(angles) * radii, np.sin(angles) * radii],
        "comb": np.array([*teeth[:-1], (n // 4 - 1, 0), (0, 0)], float),
        "spiral": np.r_[outer, inner],
        "square with collinear corners": np.concatenate([
            np.c_[np.linspace(0, 1, n // 4, endpoint=False), np.zeros(n // 4)],
            np.c_[np.ones(n // 4), np.linspace(0, 1, n // 4, endpoint=False)],
            np.c_[np.linspace(1, 0, n // 4, endpoint=False), np.ones(n // 4)],
            np.c_[np.zeros(n // 4), np.linspace(1, 0, n // 4, endpoint=False)]]),
    }
    return {name: p if polygon_area(p) > 0 else p[::-1].copy() for name, p in shapes.items()}


@pytest.mark.parametrize("n", [EAR_CLIP_MAX + 8, 200, 25_002])
@pytest.mark.parametrize("name", list(large_polygons(40)))
def test_large_polygons_are_tiled_exactly(name: str, n: int) -> None:
    points = large_polygons(n)[name]
    start = time.perf_counter()
    tris, faces = triangulate(np.c_[points, np.zeros(len(points))], np.array([0]),
                              np.array([len(points)]))
    seconds = time.perf_counter() - start
    assert_tiles(points, tris)
    assert (faces == 0).all()
    np.testing.assert_array_equal(tris, _sweep(points))  # the sweep's, not a fallback's
    if n < 1000:
        check_triangulation(points)  # and every centroid inside, the slow way
    else:  # a loose bound (the benchmark measures it): the old ear clipper took minutes
        assert seconds < 30, f"{seconds:.1f} s for {n} corners"


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(1.0, 3.0), st.floats(0.2, 3.0)), min_size=EAR_CLIP_MAX + 1,
                max_size=160))
def test_random_large_star_shaped_polygons(points: list[tuple[float, float]]) -> None:
    """Star-shaped polygons past the ear-clipping size: random angular gaps and radii."""
    gaps = np.array([g for g, _ in points])
    angles = 2 * np.pi * np.cumsum(gaps) / gaps.sum()
    radii = np.array([r for _, r in points])
    polygon = np.c_[radii * np.cos(angles), radii * np.sin(angles)]
    tris, _ = triangulate(np.c_[polygon, np.zeros(len(polygon))], np.array([0]),
                          np.array([len(polygon)]))
    assert_tiles(polygon, tris)


@pytest.mark.parametrize("n", [EAR_CLIP_MAX + 20, FALLBACK_MAX + 500])
def test_a_large_polygon_that_crosses_itself_still_gives_n_minus_2_triangles(n: int) -> None:
    """A figure-eight (not simple): no valid tiling exists; ear clipping (small) or a fan
    (large) still covers it, quickly, instead of stalling the conversion."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    eight = np.c_[np.sin(2 * t), np.sin(t), np.zeros(n)]
    start = time.perf_counter()
    tris, _ = triangulate(eight, np.array([0]), np.array([n]))
    assert tris.shape == (n - 2, 3) and time.perf_counter() - start < 30
    assert sorted(set(tris.ravel().tolist())) == list(range(n))


def test_a_25k_corner_polygon_converts(tmp_path: Path) -> None:
    """End to end through ufbx: one face of 25 002 corners (a spiky outline in the file's
    ground plane) becomes 25 000 triangles that tile it, wound like the face."""
    points = large_polygons(25_002)["star"]
    src = write_fbx(tmp_path / "outline.fbx", corners=[(x, 0.0, -y) for x, y in points],
                    polygons=[list(range(len(points)))])
    convert_file(src, tmp_path / "outline.snw", corner_map=True)
    mesh = load_asset(tmp_path / "outline.snw").meshes[0]
    # All corners differ, so vertex i is corner i; (x, -z) is the face's own plane.
    np.testing.assert_array_equal(mesh.corner_vertices, np.arange(len(points)))
    plane = np.c_[mesh.positions[:, 0], -mesh.positions[:, 2]].astype(np.float64)
    np.testing.assert_allclose(plane, points, atol=1e-6)
    assert_tiles(points, mesh.indices.reshape(-1, 3).astype(np.int64))
