"""Mesh queries against brute force over every triangle, in plain numpy written here: ray
casts, sphere and capsule casts, closest points and contacts, on random soups (degenerate and
sliver triangles among them) and crafted cases (edges, corners, parallel rays, zero-length
sweeps, exactly touching)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sinewy.collision.mesh import MeshError, TriangleMesh
from sinewy.core.bvh import build_bvh

# ---------------------------------------------------------------- the references


def ref_ray(o, d, tris):
    """Distance along unit d to each triangle: the plane crossing, kept when it lies inside by
    the signs of the three edge cross products (inf: miss)."""
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    n = np.cross(b - a, c - a)
    denom = n @ d
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((a - o) * n).sum(1) / denom
    x = o + t[:, None] * d
    inside = np.ones(len(tris), bool)
    for p, q in ((a, b), (b, c), (c, a)):
        inside &= (np.cross(q - p, x - p) * n).sum(1) >= -1e-9 * (n * n).sum(1)
    ok = inside & (np.abs(denom) > 1e-12 * np.linalg.norm(n, axis=1)) & (t >= 0)
    return np.where(ok, t, np.inf)


def ref_point_distance(p, tris):
    """Distance from points p (..., 3) to each triangle (..., T): the plane's foot where it
    falls inside, else the nearest of the three edges (each clamped to its segment)."""
    p = np.asarray(p, float)[..., None, :]
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    n = np.cross(b - a, c - a)
    nn = (n * n).sum(-1)
    best = np.inf
    with np.errstate(divide="ignore", invalid="ignore"):
        for s, e in ((a, b), (b, c), (c, a)):
            se = e - s
            ll = (se * se).sum(-1)
            f = np.clip(np.where(ll > 0, ((p - s) * se).sum(-1) / np.where(ll > 0, ll, 1), 0),
                        0, 1)
            best = np.minimum(best, np.linalg.norm(p - (s + se * f[..., None]), axis=-1))
        height = ((p - a) * n).sum(-1) / np.where(nn > 0, nn, 1)
        foot = p - n * height[..., None]
        inside = nn > 1e-18
        for s, e in ((a, b), (b, c), (c, a)):
            inside = inside & ((np.cross(e - s, foot - s) * n).sum(-1) >= 0)
        plane = np.abs(height) * np.sqrt(nn)
    return np.where(inside, np.minimum(plane, best), best)


SAMPLES = 120


def ref_segment_distance(p, q, tris):
    """Distance from segments p..q (..., 3) to each triangle, over points spaced along them
    (an upper bound, within half a spacing of the true one)."""
    f = np.linspace(0, 1, SAMPLES)[:, None]
    points = p[..., None, :] + (q - p)[..., None, :] * f
    return ref_point_distance(points, tris).min(axis=-2)


# ---------------------------------------------------------------- scenes

coords = st.floats(-3, 3, allow_nan=False, width=32)


@st.composite
def soups(draw, low=1, high=40):
    n = draw(st.integers(low, high))
    seed = draw(st.integers(0, 2**31))
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-3, 3, (n, 1, 3))
    tris = centres + rng.normal(0, 0.7, (n, 3, 3))
    kind = rng.integers(0, 6, n)
    tris[kind == 0, 2] = tris[kind == 0, 1]  # a segment
    tris[kind == 1, 2] = (tris[kind == 1, 0] + tris[kind == 1, 1]) / 2  # collinear
    tris[kind == 2, 2] = tris[kind == 2, 0] + (tris[kind == 2, 1] - tris[kind == 2, 0]) * 0.5 \
        + 1e-4  # a sliver
    return tris


def as_mesh(tris):
    positions = tris.reshape(-1, 3)
    return TriangleMesh(positions, np.arange(len(positions)).reshape(-1, 3))


def original(mesh, triangle):
    return mesh.source[triangle]


# ---------------------------------------------------------------- the tree


@settings(max_examples=20, deadline=None)
@given(soups(1, 300))
def test_every_triangle_is_in_one_leaf_inside_its_boxes(tris):
    positions = tris.reshape(-1, 3).astype(np.float32)
    triangles = np.arange(len(positions)).reshape(-1, 3)
    nodes, order = build_bvh(positions, triangles)
    assert sorted(order.tolist()) == list(range(len(tris)))
    leaf = nodes["count"] > 0
    seen = np.zeros(len(tris), int)
    corners = positions[triangles[order]]
    parent_of = {}
    for i in np.flatnonzero(~leaf):
        parent_of[int(nodes["first"][i])] = parent_of[int(nodes["first"][i]) + 1] = int(i)
    for i in np.flatnonzero(leaf):
        f, c = int(nodes["first"][i]), int(nodes["count"][i])
        seen[f:f + c] += 1
        box = corners[f:f + c].reshape(-1, 3)
        node = int(i)
        while True:  # inside its own box and every ancestor's
            assert (box >= nodes["low"][node]).all() and (box <= nodes["high"][node]).all()
            if node == 0:
                break
            node = parent_of[node]
    assert (seen == 1).all()


# ---------------------------------------------------------------- rays


@settings(max_examples=30, deadline=None)
@given(soups(), st.integers(0, 2**31))
def test_rays_match_brute_force(tris, seed):
    rng = np.random.default_rng(seed)
    mesh = as_mesh(tris)
    o = rng.uniform(-5, 5, (30, 3))
    d = rng.normal(size=(30, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    hits = mesh.raycast(o, d)
    for k in range(len(o)):
        ref = ref_ray(o[k], d[k], tris)
        best = ref.min()
        if np.isinf(best):
            assert not hits.hit[k] or _grazing(hits.distance[k], o[k], d[k], tris)
            continue
        assert hits.hit[k]
        assert hits.distance[k] == pytest.approx(best, rel=1e-6, abs=1e-6)
        assert ref[original(mesh, hits.triangle[k])] == pytest.approx(best, abs=1e-5)
        assert np.allclose(hits.point[k], o[k] + d[k] * best, atol=1e-5)
        n = hits.normal[k]
        assert n @ d[k] <= 1e-9 and np.linalg.norm(n) == pytest.approx(1)


def _grazing(t, o, d, tris):
    """A hit the reference's edge sign test missed by rounding: the point is on a triangle."""
    return ref_point_distance(o + d * t, tris).min() < 1e-6


def test_crafted_rays_edges_corners_and_parallel():
    tris = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[1, 0, 0], [1, 1, 0], [0, 1, 0]]],
                    float)
    mesh = as_mesh(tris)
    down = (0, 0, -1)
    hits = mesh.raycast([[0.5, 0.5, 2], [0, 0, 2], [1, 1, 1], [0.25, 0.25, 3], [0.5, 0.5, 0],
                         [2, 2, 1]], [down] * 6)
    assert hits.distance[:4].tolist() == [2.0, 2.0, 1.0, 3.0]  # shared edge, corners, face
    assert not hits.hit[5]  # beside the mesh
    assert hits.hit[4] and hits.distance[4] == 0  # starts on the face
    parallel = mesh.raycast([[-1, 0.5, 0]], [(1, 0, 0)])  # in the plane: no face to hit
    assert not parallel.hit[0]
    limited = mesh.raycast([[0.5, 0.5, 2]], [down], max_distance=1.5)
    assert not limited.hit[0]


def test_bad_rays_are_refused_by_name():
    mesh = as_mesh(np.zeros((1, 3, 3)))
    with pytest.raises(MeshError, match="directions\\[0\\]: zero"):
        mesh.raycast([[0, 0, 0]], [[0, 0, 0]])
    with pytest.raises(MeshError, match="origins\\[1\\]"):
        mesh.raycast([[0, 0, 0], [np.nan, 0, 0]], [[1, 0, 0], [1, 0, 0]])
    with pytest.raises(MeshError, match="triangles index vertices"):
        TriangleMesh(np.zeros((3, 3)), [[0, 1, 3]])


# ---------------------------------------------------------------- casts


def _check_cast(hits, k, distance_at, motion, tol):
    """The reference's view of cast k (``distance_at(times)``: the gap at each time): touching
    (within tol) at its fraction, apart at every earlier sampled time, apart all along when it
    reports no hit."""
    if hits.hit[k]:
        t = hits.fraction[k]
        assert 0 <= t <= 1
        gap = distance_at(np.array([t]))[0]
        assert gap <= tol, (t, gap)
        if t > 0:
            assert (distance_at(np.linspace(0, t, 10)[:-1]) >= -tol).all(), t
        assert hits.distance[k] == pytest.approx(t * np.linalg.norm(motion), abs=1e-9)
    else:
        assert (distance_at(np.linspace(0, 1, 30)) >= -tol).all()


@settings(max_examples=20, deadline=None)
@given(soups(1, 25), st.integers(0, 2**31))
def test_sphere_casts_match_brute_force(tris, seed):
    rng = np.random.default_rng(seed)
    mesh = as_mesh(tris)
    n = 12
    o = rng.uniform(-5, 5, (n, 3))
    r = rng.uniform(0.05, 1.0, n)
    m = rng.normal(0, 4, (n, 3))
    m[0] = 0  # a zero-length sweep: an overlap test
    hits = mesh.sphere_cast(o, r, m)
    for k in range(n):
        def gap(s, k=k):
            return ref_point_distance(o[k] + m[k] * s[:, None], tris).min(-1) - r[k]

        _check_cast(hits, k, gap, m[k], 1e-6)


@settings(max_examples=15, deadline=None)
@given(soups(1, 15), st.integers(0, 2**31))
def test_capsule_casts_match_brute_force(tris, seed):
    rng = np.random.default_rng(seed)
    mesh = as_mesh(tris)
    n = 8
    p = rng.uniform(-5, 5, (n, 3))
    q = p + rng.normal(0, 1, (n, 3))
    r = rng.uniform(0.05, 0.8, n)
    m = rng.normal(0, 4, (n, 3))
    m[0] = 0
    hits = mesh.capsule_cast(p, q, r, m)
    for k in range(n):
        def gap(s, k=k):
            shift = m[k] * s[:, None]
            return ref_segment_distance(p[k] + shift, q[k] + shift, tris).min(-1) - r[k]

        spacing = np.linalg.norm(q[k] - p[k]) / (SAMPLES - 1)
        _check_cast(hits, k, gap, m[k], spacing / 2 + 1e-6)


def test_capsule_exactly_touching_and_sweeping_into_an_edge():
    tris = np.array([[[0, 0, 0], [4, 0, 0], [0, 0, 4]]], float)
    mesh = as_mesh(tris)
    # resting exactly on the face: a hit at the start
    touching = mesh.capsule_cast([[1, 0.5, 1]], [[1, 2, 1]], 0.5, [[0, -1, 0]])
    assert touching.fraction[0] == 0
    # lying along x, falling onto the face: the lower side meets it when y drops by 1
    flat = mesh.capsule_cast([[0.5, 1.5, 1]], [[2, 1.5, 1]], 0.5, [[0, -2, 0]])
    assert flat.fraction[0] == pytest.approx(0.5)
    assert np.allclose(flat.normal[0], (0, 1, 0))
    # upright, moving sideways into the edge x+z=4 from beyond it: the side meets it
    edge = mesh.capsule_cast([[3, -1, 3]], [[3, 1, 3]], 0.5, [[-2, 0, -2]])
    gap = (6 - 4) / np.sqrt(2)
    assert edge.distance[0] == pytest.approx(gap - 0.5, abs=1e-9)


# ---------------------------------------------------------------- closest points, contacts


@settings(max_examples=20, deadline=None)
@given(soups(1, 60), st.integers(0, 2**31))
def test_closest_points_match_brute_force(tris, seed):
    rng = np.random.default_rng(seed)
    mesh = as_mesh(tris)
    points = rng.uniform(-6, 6, (20, 3))
    triangle, distance, point = mesh.closest_points(points)
    for k in range(len(points)):
        ref = ref_point_distance(points[k], tris)
        assert distance[k] == pytest.approx(ref.min(), abs=1e-7)
        assert np.linalg.norm(point[k] - points[k]) == pytest.approx(ref.min(), abs=1e-7)
        assert ref[original(mesh, triangle[k])] == pytest.approx(ref.min(), abs=1e-7)
    near = mesh.closest_points(points, max_distance=0.5)
    assert (near[0] >= 0).tolist() == (distance <= 0.5).tolist()


@settings(max_examples=20, deadline=None)
@given(soups(1, 60), st.integers(0, 2**31))
def test_sphere_and_capsule_contacts_match_brute_force(tris, seed):
    rng = np.random.default_rng(seed)
    mesh = as_mesh(tris)
    centres = rng.uniform(-4, 4, (10, 3))
    radii = rng.uniform(0.1, 1.5, 10)
    contacts = mesh.sphere_contacts(centres, radii)
    found = set(zip(contacts.shape.tolist(), original(mesh, contacts.triangle).tolist(),
                    strict=True))
    for k in range(len(centres)):
        ref = ref_point_distance(centres[k], tris)
        for j in range(len(tris)):
            if ref[j] < radii[k] - 1e-7:
                assert (k, j) in found
            elif ref[j] > radii[k] + 1e-7:
                assert (k, j) not in found
    for row, (k, j) in enumerate(zip(contacts.shape, original(mesh, contacts.triangle),
                                     strict=True)):
        depth = radii[k] - ref_point_distance(centres[k], tris[j:j + 1])[0]
        assert contacts.depth[row] == pytest.approx(depth, abs=1e-7)
        # moved out along the normal by the depth, it just touches
        moved = centres[k] + contacts.normal[row] * contacts.depth[row]
        assert ref_point_distance(moved, tris[j:j + 1])[0] == pytest.approx(radii[k], abs=1e-6)
    p, q = centres, centres + rng.normal(0, 1, (10, 3))
    capsules = mesh.capsule_contacts(p, q, radii)
    found = set(zip(capsules.shape.tolist(), original(mesh, capsules.triangle).tolist(),
                    strict=True))
    for k in range(len(p)):
        ref = ref_segment_distance(p[k], q[k], tris)
        spacing = np.linalg.norm(q[k] - p[k]) / (SAMPLES - 1)
        for j in range(len(tris)):
            if ref[j] < radii[k] - 1e-7:
                assert (k, j) in found
            elif ref[j] - spacing > radii[k] + 1e-7:
                assert (k, j) not in found


@settings(max_examples=20, deadline=None)
@given(soups(1, 30), st.integers(0, 2**31))
def test_box_contacts_agree_with_sampled_triangles(tris, seed):
    rng = np.random.default_rng(seed)
    mesh = as_mesh(tris)
    n = 6
    centres = rng.uniform(-3, 3, (n, 3))
    rot = np.linalg.qr(rng.normal(size=(n, 3, 3)))[0]
    half = rng.uniform(0.2, 1.5, (n, 3))
    contacts = mesh.box_contacts(centres, rot, half)
    found = set(zip(contacts.shape.tolist(), original(mesh, contacts.triangle).tolist(),
                    strict=True))
    u, v = np.meshgrid(np.linspace(0, 1, 25), np.linspace(0, 1, 25))
    keep = u + v <= 1
    bary = np.stack([1 - u[keep] - v[keep], u[keep], v[keep]], 1)
    for k in range(n):
        for j in range(len(tris)):
            samples = bary @ tris[j]
            local = (samples - centres[k]) @ rot[k]
            if (np.abs(local) < half[k] - 1e-9).all(axis=1).any():
                assert (k, j) in found  # a point of the triangle is inside the box
    for row, (k, j) in enumerate(zip(contacts.shape, original(mesh, contacts.triangle),
                                     strict=True)):
        moved = centres[k] + contacts.normal[row] * (contacts.depth[row] + 1e-6)
        local = (bary @ tris[j] - moved) @ rot[k]
        assert not (np.abs(local) < half[k] - 1e-6).all(axis=1).any()  # separated
