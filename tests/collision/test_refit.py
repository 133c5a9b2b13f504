"""A refitted mesh answers as a mesh built afresh at the moved positions: the tree keeps its
shape, its boxes follow the triangles (checked against a brute-force ray test in numpy)."""

from __future__ import annotations

import numpy as np
import pytest
from sinewy.collision.mesh import MeshError, TriangleMesh


def brute_rays(corners: np.ndarray, origins: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """The nearest hit distance of each ray over every triangle (Moller-Trumbore in numpy)."""
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    e1, e2 = b - a, c - a
    best = np.full(len(origins), np.inf)
    for k, (o, d) in enumerate(zip(origins, directions, strict=True)):
        p = np.cross(d, e2)
        det = np.einsum("ij,ij->i", e1, p)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1 / det
            s = o - a
            u = np.einsum("ij,ij->i", s, p) * inv
            q = np.cross(s, e1)
            v = (q @ d) * inv
            t = np.einsum("ij,ij->i", e2, q) * inv
        ok = (np.abs(det) > 1e-12) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
        best[k] = t[ok].min() if ok.any() else np.inf
    return best


def test_refit_moves_the_hits_with_the_triangles() -> None:
    rng = np.random.default_rng(3)
    centres = rng.uniform(-10, 10, (60, 3))
    corners = centres[:, None, :] + rng.uniform(-1, 1, (60, 3, 3))
    positions = corners.reshape(-1, 3)
    triangles = np.arange(len(positions)).reshape(-1, 3)
    mesh = TriangleMesh(positions, triangles)
    moved = positions.copy()
    moved[:90] += (0.0, 6.0, -3.0)  # a third of the triangles move far out of their boxes
    mesh.refit(moved)
    origins = rng.uniform(-12, 12, (200, 3))
    aims = moved[triangles].mean(axis=1)[rng.integers(0, 60, 200)]  # at a triangle's middle
    directions = aims - origins
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    hits = mesh.raycast(origins, directions)
    expected = brute_rays(moved[triangles], origins, directions)
    assert np.isfinite(expected).sum() > 150  # rays hit, moved triangles among them
    np.testing.assert_allclose(hits.distance, expected, rtol=1e-5, atol=1e-5)
    low = mesh.nodes["low"][0]
    np.testing.assert_allclose(low, moved.min(axis=0), atol=1e-6)  # the root grew


def test_refit_refuses_other_shapes() -> None:
    mesh = TriangleMesh(np.eye(3), [[0, 1, 2]], name="door")
    with pytest.raises(MeshError, match=r"door: refit positions .*expected finite floats"):
        mesh.refit(np.zeros((4, 3)))


def test_refit_forgets_what_earlier_queries_derived_from_the_old_positions() -> None:
    """A lift: a square floor at y = 0 answers one query (which keeps derived arrays), then is
    refitted 1 m up; a capsule whose bottom sphere dips 0.1 m into the raised floor touches it
    there (depth radius - height of the sphere's centre above the floor, by hand), and a capsule
    resting on the old floor no longer does."""
    square = np.array([(-2, 0, -2), (2, 0, -2), (2, 0, 2), (-2, 0, 2)], np.float64)
    mesh = TriangleMesh(square, [[0, 1, 2], [0, 2, 3]], name="lift")
    low = mesh.capsule_contacts([(0, 0.3, 0)], [(0, 1.5, 0)], 0.4)
    assert len(low.depth) and np.allclose(low.depth, 0.1)  # the old floor, before the move
    mesh.refit(square + np.array([0.0, 1.0, 0.0]))
    raised = mesh.capsule_contacts([(0, 1.3, 0)], [(0, 2.5, 0)], 0.4)
    assert len(raised.depth) and np.allclose(raised.depth, 0.4 - (1.3 - 1.0))
    np.testing.assert_allclose(raised.normal, [(0, 1, 0)] * len(raised.depth), atol=1e-6)
    assert not len(mesh.capsule_contacts([(0, 0.3, 0)], [(0, 0.5, 0)], 0.4).depth)


def test_a_character_rides_a_refitted_lift() -> None:
    """The controller keeps what it derived from the mesh between moves: a lift floor raised
    2 cm a step for 50 steps carries a character standing on it to 1 m (its feet a skin above
    the floor), as the lift's own height says."""
    from sinewy.collision.controller import CharacterControllers

    square = np.array([(-2, 0, -2), (2, 0, -2), (2, 0, 2), (-2, 0, 2)], np.float64)
    mesh = TriangleMesh(square, [[0, 1, 2], [0, 2, 3]], name="lift")
    chars = CharacterControllers([(0, 0.01, 0)], radius=0.4, height=1.8)
    chars.move(mesh, [(0, -0.01, 0)])
    assert chars.grounded[0]
    for step in range(1, 51):
        mesh.refit(square + np.array([0.0, 0.02 * step, 0.0]))
        chars.move(mesh, [(0, -0.005, 0)])  # gravity's pull, each step
    assert chars.grounded[0]
    assert chars.positions[0, 1] == pytest.approx(1.0 + chars.skin, abs=0.01)
