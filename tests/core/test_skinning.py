"""The core linear-blend-skinning kernel against a plain per-vertex, per-influence loop: any
influence count, 8-wide skins whose vertices mostly use 4, batch axes, normals, ``out=`` that
allocates nothing, and clear errors for bad shapes."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest
from sinewy.core.skinning import LinearBlendSkin, skinning_matrices


def reference(palette: np.ndarray, joints: np.ndarray, weights: np.ndarray,
              points: np.ndarray, *, translate: bool = True) -> np.ndarray:
    """One vertex and one influence at a time, float64."""
    out = np.zeros((len(points), 3))
    for v in range(len(points)):
        for j, w in zip(joints[v], weights[v], strict=True):
            m = palette[j].astype(np.float64)
            out[v] += w * (m[:3, :3] @ points[v] + (m[:3, 3] if translate else 0.0))
    return out


def random_skin(rng: np.random.Generator, vertices: int, width: int, bones: int,
                narrow: float = 0.0) -> tuple[np.ndarray, ...]:
    palette = rng.normal(size=(bones, 4, 4)).astype(np.float32)
    palette[:, 3] = (0, 0, 0, 1)
    joints = rng.integers(0, bones, (vertices, width)).astype(np.uint16)
    weights = rng.random((vertices, width)).astype(np.float32)
    if narrow:
        weights[rng.random(vertices) < narrow, 4:] = 0
    weights /= weights.sum(axis=1, keepdims=True)
    positions = rng.normal(size=(vertices, 3)).astype(np.float32)
    normals = rng.normal(size=(vertices, 3)).astype(np.float32)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return palette, joints, weights, positions, normals


@pytest.mark.parametrize(("width", "narrow"), [(1, 0.0), (4, 0.0), (6, 0.5), (8, 0.7),
                                               (8, 0.0)])
def test_positions_and_normals_match_the_loop(width: int, narrow: float) -> None:
    rng = np.random.default_rng(width)
    palette, joints, weights, positions, normals = random_skin(rng, 200, width, 9, narrow)
    kernel = LinearBlendSkin(joints, weights, positions, normals)
    got_normals = np.empty((200, 3), np.float32)
    got = kernel.skin(palette, normals_out=got_normals)
    np.testing.assert_allclose(got, reference(palette, joints, weights, positions), atol=2e-5)
    want = reference(palette, joints, weights, normals, translate=False)
    want /= np.linalg.norm(want, axis=1, keepdims=True)
    np.testing.assert_allclose(got_normals, want, atol=2e-5)


def test_a_vertex_does_not_depend_on_its_neighbours() -> None:
    """In an 8-wide skin a vertex using more than 4 influences gets the one-sum result, the
    same bits whether or not the other vertices are narrow."""
    rng = np.random.default_rng(4)
    palette, joints, weights, positions, _ = random_skin(rng, 100, 8, 7, narrow=0.6)
    mixed = LinearBlendSkin(joints, weights, positions, dtype=np.float64).skin(
        palette.astype(np.float64))
    wide = np.flatnonzero(np.any(weights[:, 4:] != 0, axis=1))
    alone = LinearBlendSkin(joints[wide], weights[wide], positions[wide],
                            dtype=np.float64).skin(palette.astype(np.float64))
    np.testing.assert_array_equal(mixed[wide], alone)


def test_batch_axes_are_carried() -> None:
    rng = np.random.default_rng(5)
    palette, joints, weights, positions, _ = random_skin(rng, 50, 4, 6)
    frames = np.stack([palette, palette * 2, palette[::-1]])
    frames[..., 3, :] = (0, 0, 0, 1)
    got = LinearBlendSkin(joints, weights, positions).skin(frames)
    assert got.shape == (3, 50, 3)
    for f in range(3):
        np.testing.assert_allclose(got[f], reference(frames[f], joints, weights, positions),
                                   atol=5e-5)


def test_skinning_matrices_and_bound_bones() -> None:
    rng = np.random.default_rng(6)
    world = rng.normal(size=(2, 10, 4, 4)).astype(np.float32)
    world[..., 3, :] = (0, 0, 0, 1)
    bones = np.array([7, 2, 9])
    binds = rng.normal(size=(3, 4, 4)).astype(np.float32)
    binds[:, 3] = (0, 0, 0, 1)
    palette = skinning_matrices(world, bones, binds)
    for f in range(2):
        for k, bone in enumerate(bones):
            np.testing.assert_allclose(palette[f, k], world[f, bone] @ binds[k], atol=1e-5)
    _, joints, weights, positions, _ = random_skin(rng, 30, 4, 3)
    kernel = LinearBlendSkin(joints, weights, positions, bones=bones, inverse_bind=binds)
    np.testing.assert_allclose(kernel.skin_world(world), kernel.skin(palette), atol=1e-5)


def test_a_frame_with_out_allocates_nothing() -> None:
    """After the first call (which makes the scratch arrays), a call with ``out=`` allocates
    no array: what tracemalloc sees is numpy's iterator bookkeeping, a few kB whatever the
    vertex count (one output array here is 720 kB)."""
    rng = np.random.default_rng(7)
    vertices = 30_000
    worlds = [np.tile(np.eye(4, dtype=np.float32), (2, 12, 1, 1)) for _ in range(3)]
    for step, world in enumerate(worlds):
        world[:, :, 0, 3] = 0.1 * step
    _, joints, weights, positions, normals = random_skin(rng, vertices, 8, 12, narrow=0.8)
    kernel = LinearBlendSkin(joints, weights, positions, normals, bones=np.arange(12),
                             inverse_bind=np.tile(np.eye(4, dtype=np.float32), (12, 1, 1)))
    out = np.empty((2, vertices, 3), np.float32)
    normals_out = np.empty_like(out)
    kernel.skin_world(worlds[0], out=out, normals_out=normals_out)
    tracemalloc.start()
    try:
        for world in worlds:
            kernel.skin_world(world, out=out, normals_out=normals_out)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 16_384, peak
    np.testing.assert_allclose(out[:, :, 0], np.tile(positions[:, 0] + 0.2, (2, 1)), atol=1e-5)


@pytest.mark.parametrize(("args", "message"), [
    ((np.zeros((5, 4)), np.zeros((5, 3)), np.zeros((5, 3))), "same .V, W. shape"),
    ((np.zeros((5, 4)), np.zeros((5, 4)), np.zeros((4, 3))), r"positions \(4, 3\)"),
])
def test_bad_shapes_are_named(args: tuple, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        LinearBlendSkin(*args)


def test_bad_palette_and_missing_normals() -> None:
    kernel = LinearBlendSkin(np.zeros((2, 1)), np.ones((2, 1)), np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"palette \(3, 4\)"):
        kernel.skin(np.zeros((3, 4)))
    with pytest.raises(ValueError, match="no normals bound"):
        kernel.skin(np.zeros((1, 4, 4)), normals_out=np.zeros((2, 3), np.float32))
    with pytest.raises(ValueError, match="no bones"):
        kernel.skin_world(np.zeros((1, 4, 4)))


def test_place_puts_the_skinned_vertex_at_world_node_times_matrix_written_out() -> None:
    """A Maya skin moved after binding (``skin_to_node``): one vertex, one bone, every number
    by hand. The bone (node 1) is translated by (0, 2, 0) with inverse bind identity, so the
    vertex (1, 0, 0) skins to (1, 2, 0); the mesh's node (node 0) is turned 90 deg about z
    and moved by (10, 0, 0); the correction matrix is a translation by (0, 0, 5). So the
    placed vertex is R_z(90) (1, 2, 5) + (10, 0, 0) = (-2 + 10, 1, 5); its normal (1, 0, 0)
    turns to (0, 1, 0)."""
    node = np.array([[0.0, -1, 0, 10], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    bone = np.eye(4)
    bone[1, 3] = 2.0
    correction = np.eye(4)
    correction[2, 3] = 5.0
    world = np.stack([node, bone])
    for dtype in (np.float32, np.float64):
        skin = LinearBlendSkin([[0]], [[1.0]], [[1.0, 0.0, 0.0]], [[1.0, 0.0, 0.0]],
                               bones=np.array([1]), inverse_bind=np.eye(4)[None],
                               place=(0, correction), dtype=dtype)
        normals = np.empty((1, 3), dtype)
        positions = skin.skin_world(world, normals_out=normals)
        np.testing.assert_allclose(positions, [[8.0, 1.0, 5.0]], atol=1e-6)
        np.testing.assert_allclose(normals, [[0.0, 1.0, 0.0]], atol=1e-6)
