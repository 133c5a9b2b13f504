"""Benchmarks of sinewy.collision's triangle meshes, each with its baseline measured in the same
run, in CPU time (``_common.best_time``; the machine is shared):

- ``collision.mesh.ray.1k``: 1000 rays against a 100k-triangle terrain, the BVH walk against
  trimesh's ray-triangle intersector (its rtree of triangle boxes) on the same mesh and rays;
- ``collision.mesh.capsule.100``: 100 capsule characters each moving one step over that level,
  against the same controller over a one-leaf tree (every triangle gathered for every
  character, each sweep culling all of them by separating axes before its exact tests), run
  on ``BRUTE`` characters and scaled to 100;
- ``collision.bvh.build.100k``: building the BVH over the 100k triangles, against building
  trimesh's rtree over them; ``collision.bvh.open.100k``: opening the stored tree from a
  ``.snw`` (load and make the ``TriangleMesh``), against building it.

Run: ``.venv/bin/python bench/bench_collision_mesh.py``.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import trimesh
from _common import best_time, record
from sinewy.collision.controller import CharacterControllers
from sinewy.collision.mesh import TriangleMesh
from sinewy.core.assets import Asset, Nodes, load_asset, write_asset
from sinewy.core.assets.model import CollisionMesh
from sinewy.core.bvh import NODE, build_bvh

SIDE = 225  # grid vertices a side: 2 * 224^2 = 100352 triangles
RAYS = 1000
CHARACTERS = 100
BRUTE = 5


def terrain() -> tuple[np.ndarray, np.ndarray]:
    """A 100 m x 100 m height field of 100k triangles, hills up to 3 m."""
    x, z = np.meshgrid(np.linspace(0, 100, SIDE), np.linspace(0, 100, SIDE))
    y = 1.5 * np.sin(x * 0.21) * np.cos(z * 0.17) + 1.5 * np.sin(x * 0.05 + z * 0.07)
    positions = np.stack([x, y, z], -1).reshape(-1, 3).astype(np.float32)
    i = np.arange(SIDE * SIDE).reshape(SIDE, SIDE)
    a, b, c, d = i[:-1, :-1], i[:-1, 1:], i[1:, :-1], i[1:, 1:]
    triangles = np.concatenate([np.stack([a, c, b], -1).reshape(-1, 3),
                                np.stack([b, c, d], -1).reshape(-1, 3)])
    return positions, triangles


def bench_rays(rng: np.random.Generator, positions: np.ndarray, triangles: np.ndarray) -> None:
    mesh = TriangleMesh(positions, triangles)
    origins = rng.uniform((0, 6, 0), (100, 12, 100), (RAYS, 3))
    directions = rng.normal(size=(RAYS, 3))
    directions[:, 1] = -np.abs(directions[:, 1]) - 0.2
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    ours = best_time(lambda: mesh.raycast(origins, directions), repeat=5)
    other = trimesh.Trimesh(positions, triangles, process=False)
    intersector = trimesh.ray.ray_triangle.RayMeshIntersector(other)
    intersector.intersects_first(origins[:10], directions[:10])  # builds its tree: not timed
    theirs = best_time(lambda: intersector.intersects_first(origins, directions), repeat=1)
    hits = mesh.raycast(origins, directions)
    first = intersector.intersects_first(origins, directions)
    assert np.array_equal(np.where(hits.hit, mesh.source[np.maximum(hits.triangle, 0)], -1)
                          >= 0, first >= 0), "the two disagree on which rays hit"
    record("collision.mesh.ray.1k", ours * 1e3, "ms", "trimesh RayMeshIntersector",
           theirs * 1e3, {"rays": RAYS, "triangles": len(triangles), "clock": "cpu"})


def _characters(rng: np.random.Generator, mesh: TriangleMesh, n: int) -> CharacterControllers:
    xz = rng.uniform(10, 90, (n, 2))
    tops = mesh.raycast(np.stack([xz[:, 0], np.full(n, 20.0), xz[:, 1]], 1),
                        np.tile([0.0, -1.0, 0.0], (n, 1)))
    chars = CharacterControllers(np.stack([xz[:, 0], tops.point[:, 1] + 0.02, xz[:, 1]], 1))
    for _ in range(3):  # settle onto the ground
        chars.move(mesh, np.tile([0.0, -0.05, 0.0], (n, 1)))
    return chars


def bench_capsules(rng: np.random.Generator, positions: np.ndarray,
                   triangles: np.ndarray) -> None:
    mesh = TriangleMesh(positions, triangles)
    chars = _characters(rng, mesh, CHARACTERS)
    start = chars.positions.copy()
    step = np.zeros((CHARACTERS, 3))
    step[:, [0, 2]] = rng.normal(0, 1, (CHARACTERS, 2))
    step *= (5 / 60) / np.linalg.norm(step, axis=1)[:, None]  # 5 m/s at 60 Hz
    step[:, 1] = -9.81 / 60 / 60

    def frame() -> None:
        chars.positions = start.copy()
        chars.move(mesh, step)

    ours = best_time(frame, repeat=15)
    leaf = np.zeros(1, NODE)
    leaf["low"], leaf["high"] = positions.min(0), positions.max(0)
    leaf["count"] = len(triangles)
    brute = TriangleMesh(positions, triangles[mesh.source], nodes=leaf)
    few = CharacterControllers(start[:BRUTE])
    few.grounded[:] = chars.grounded[:BRUTE]

    def brute_frame() -> None:
        few.positions = start[:BRUTE].copy()
        few.move(brute, step[:BRUTE])

    theirs = best_time(brute_frame, repeat=1) * CHARACTERS / BRUTE
    record("collision.mesh.capsule.100", ours * 1e3, "ms", "one-leaf tree (every triangle)",
           theirs * 1e3, {"characters": CHARACTERS, "triangles": len(triangles),
                          "brute_characters": BRUTE, "clock": "cpu"})


def bench_build_and_open(positions: np.ndarray, triangles: np.ndarray) -> None:
    build = best_time(lambda: build_bvh(positions, triangles), repeat=3)
    other = trimesh.Trimesh(positions, triangles, process=False)

    def rtree() -> None:
        other._cache.clear()
        other.triangles_tree  # noqa: B018 (the property builds the tree)

    theirs = best_time(rtree, repeat=1)
    record("collision.bvh.build.100k", build, "s", "trimesh triangles_tree (rtree)", theirs,
           {"triangles": len(triangles), "clock": "cpu"})
    nodes, order = build_bvh(positions, triangles)
    mesh = CollisionMesh("level_collision", 0, positions,
                         triangles[order].astype(np.uint32), nodes)
    asset = Asset(Nodes(["level"], np.array([-1], np.int32), np.array([[0, 1]], np.int32),
                        np.zeros((1, 3), np.float32), np.array([[0, 0, 0, 1]], np.float32),
                        np.ones((1, 3), np.float32), np.zeros(1, bool)),
                  collision_meshes=[mesh])
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "level.snw"
        write_asset(path, asset)

        def open_level() -> None:
            TriangleMesh.from_collision_mesh(load_asset(path, verify=False).collision_meshes[0])

        opened = best_time(open_level, repeat=7)
    record("collision.bvh.open.100k", opened * 1e3, "ms", "building the BVH", build * 1e3,
           {"triangles": len(triangles), "clock": "cpu"})


def main() -> None:
    rng = np.random.default_rng(7)
    positions, triangles = terrain()
    bench_build_and_open(positions, triangles)
    bench_rays(rng, positions, triangles)
    bench_capsules(rng, positions, triangles)


if __name__ == "__main__":
    main()
