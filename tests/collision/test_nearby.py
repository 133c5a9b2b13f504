"""Queries on gathered triangles (``Nearby``) against brute force over every triangle (the
references of test_mesh.py), and against the mesh's own walk: the same hits, the same
contacts, for rows whose sweep stays in their gathered box and for rows that leave it (which
go to the walk)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from sinewy.collision.nearby import Nearby
from test_mesh import SAMPLES, _check_cast, as_mesh, original, ref_segment_distance, soups


def _boxes(rng, p, q, r, m):
    """Gathered boxes: around the whole sweep for most rows, around its start only (so the
    sweep leaves it) for every third."""
    ends = np.stack([p, q, p + m, q + m])
    low, high = ends.min(0) - r[:, None], ends.max(0) + r[:, None]
    short = np.arange(len(p)) % 3 == 1
    low[short] = np.minimum(p, q)[short] - r[short, None]
    high[short] = np.maximum(p, q)[short] + r[short, None]
    grow = rng.uniform(0, 0.5, (len(p), 1))
    return low - grow, high + grow


@settings(max_examples=25, deadline=None)
@given(soups(1, 40), st.integers(0, 2**31))
def test_capsule_casts_on_gathered_pairs_match_brute_force_and_the_walk(tris, seed):
    rng = np.random.default_rng(seed)
    mesh = as_mesh(tris)
    n = 9
    p = rng.uniform(-4, 4, (n, 3))
    q = p + rng.normal(0, 1, (n, 3))
    q[2] = p[2]  # a sphere
    r = rng.uniform(0.05, 0.8, n)
    m = rng.normal(0, 2, (n, 3))
    m[0] = 0  # a zero-length sweep
    near = Nearby(mesh, *_boxes(rng, p, q, r, m))
    rows = rng.permutation(n)[: rng.integers(1, n + 1)]  # any subset, in any order
    hits = near.capsule_cast(rows, p[rows], q[rows], r[rows], m[rows])
    walk = mesh.capsule_cast(p[rows], q[rows], r[rows], m[rows])
    assert hits.triangle.tolist() == walk.triangle.tolist()
    assert np.array_equal(hits.fraction, walk.fraction)
    for i, k in enumerate(rows):
        def gap(s, k=k):
            shift = m[k] * s[:, None]
            return ref_segment_distance(p[k] + shift, q[k] + shift, tris).min(-1) - r[k]

        spacing = np.linalg.norm(q[k] - p[k]) / (SAMPLES - 1)
        _check_cast(hits, i, gap, m[k], spacing / 2 + 1e-6)


@settings(max_examples=25, deadline=None)
@given(soups(1, 60), st.integers(0, 2**31))
def test_contacts_on_gathered_pairs_match_brute_force_and_the_walk(tris, seed):
    rng = np.random.default_rng(seed)
    mesh = as_mesh(tris)
    n = 10
    p = rng.uniform(-4, 4, (n, 3))
    q = p + rng.normal(0, 1, (n, 3))
    r = rng.uniform(0.1, 1.5, n)
    near = Nearby(mesh, *_boxes(rng, p, q, r, rng.normal(0, 1, (n, 3))))
    rows = rng.permutation(n)[: rng.integers(1, n + 1)]
    contacts = near.capsule_contacts(rows, p[rows], q[rows], r[rows])
    walk = mesh.capsule_contacts(p[rows], q[rows], r[rows])
    found = set(zip(contacts.shape.tolist(), original(mesh, contacts.triangle).tolist(),
                    strict=True))
    assert found == set(zip(walk.shape.tolist(), original(mesh, walk.triangle).tolist(),
                            strict=True))
    assert len(found) == len(contacts)
    for i, k in enumerate(rows):
        ref = ref_segment_distance(p[k], q[k], tris)
        spacing = np.linalg.norm(q[k] - p[k]) / (SAMPLES - 1)
        for j in range(len(tris)):
            if ref[j] < r[k] - 1e-7:
                assert (i, j) in found
            elif ref[j] - spacing > r[k] + 1e-7:
                assert (i, j) not in found


def test_a_capsule_resting_on_a_grid_keeps_only_the_triangles_it_touches():
    """The separating axes cull a flat floor's triangles beside the capsule (their plane is
    the capsule's, their edges' normals part them), keeping the ones under it."""
    side = 12
    x, z = np.meshgrid(np.arange(side, dtype=float), np.arange(side, dtype=float))
    grid = np.stack([x, np.zeros_like(x), z], -1)
    a, b, c, d = grid[:-1, :-1], grid[:-1, 1:], grid[1:, :-1], grid[1:, 1:]
    tris = np.concatenate([np.stack([a, c, b], -2).reshape(-1, 3, 3),
                           np.stack([b, c, d], -2).reshape(-1, 3, 3)])
    mesh = as_mesh(tris)
    p, q = np.array([[5.5, 0.45, 5.5]]), np.array([[5.5, 1.4, 5.5]])
    r = np.array([0.4])
    near = Nearby(mesh, p - 2, q + 2)
    down = near.capsule_cast(np.array([0]), p, q, r, np.array([[0.0, -0.3, 0]]))
    assert down.hit[0] and abs(down.distance[0] - 0.05) < 1e-9
    assert 0 < mesh.tests <= 4  # of the 50 triangles gathered
    assert len(near.triangle) > 30
