"""Benchmarks of sinewy.collision: the broadphase over 10k moving spheres and 1000 ray casts
against 10k spheres, each with its baseline measured in the same run.

Run: ``.venv/bin/python bench/bench_collision.py``. Values are milliseconds, best of rounds
(the machine is shared: single runs vary).
"""

from __future__ import annotations

import os

import numpy as np
from _common import best_time, record
from scipy.spatial import cKDTree
from sinewy.collision.broadphase import Broadphase
from sinewy.collision.raycast import RayIndex

N = 10_000
BRUTE_N = 2_000  # the brute force runs on this many spheres and is scaled by (N / BRUTE_N)^2
WORLD = 60.0  # metres: a cube holding the spheres
RADII = (0.5, 1.5)
RAYS = 1_000


def scene(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    centres = rng.uniform(0, WORLD, (n, 3)).astype(np.float32)
    radii = rng.uniform(*RADII, n).astype(np.float32)
    velocity = rng.normal(0, 2, (n, 3)).astype(np.float32)
    return centres, radii, velocity


def brute_pairs(centres: np.ndarray, radii: np.ndarray) -> int:
    """All pairs by brute force, a block of rows at a time, vectorised: the pair count."""
    c = centres.astype(np.float64)
    r = radii.astype(np.float64)
    found = 0
    for lo in range(0, len(c), 256):
        d = c[lo : lo + 256, None, :] - c[None, :, :]
        reach = r[lo : lo + 256, None] + r[None, :]
        hit = np.einsum("ijk,ijk->ij", d, d) <= reach * reach
        found += int(np.triu(hit, lo + 1).sum())
    return found


def kdtree_pairs(centres: np.ndarray, radii: np.ndarray) -> int:
    """scipy's cKDTree: pairs within the largest diameter, then the exact test."""
    pairs = cKDTree(centres).query_pairs(2 * float(radii.max()), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    d = centres[i].astype(np.float64) - centres[j]
    reach = radii[i].astype(np.float64) + radii[j]
    return int((np.einsum("ij,ij->i", d, d) <= reach * reach).sum())


def bench_broadphase(rng: np.random.Generator) -> None:
    centres, radii, velocity = scene(rng, N)
    broadphase = Broadphase()
    step = np.float32(1 / 60)

    def frame() -> None:  # the spheres move, then every overlapping pair is found
        centres[:] += velocity * step
        broadphase.pairs(centres, radii)

    ours = best_time(frame, repeat=9, number=10)
    pairs = len(broadphase.pairs(centres, radii)[0])
    tests = broadphase.tests
    assert kdtree_pairs(centres, radii) == pairs
    kd = best_time(lambda: kdtree_pairs(centres, radii), repeat=9, number=10)
    small = centres[:BRUTE_N].copy(), radii[:BRUTE_N].copy()
    brute = best_time(lambda: brute_pairs(*small), repeat=9) * (N / BRUTE_N) ** 2
    params = {"n": N, "world_m": WORLD, "radii_m": list(RADII), "pairs_per_frame": pairs,
              "tests_per_frame": tests, "moving": True, "cpus": os.cpu_count(),
              "baseline_n": BRUTE_N, "baseline_scaled": "(n / baseline_n)^2",
              "timing": "best of 9 rounds of 10 frames"}
    record("collision.broadphase.10k", ours * 1e3, "ms", "brute force, numpy blocks",
           brute * 1e3, params)
    record("collision.broadphase.10k.ckdtree", ours * 1e3, "ms",
           "scipy cKDTree query_pairs(2 max radius) + exact test", kd * 1e3,
           {**params, "baseline_n": N, "baseline_scaled": False})


def bench_raycast(rng: np.random.Generator) -> None:
    centres, radii, _ = scene(rng, N)
    origins = rng.uniform(0, WORLD, (RAYS, 3))
    directions = rng.normal(size=(RAYS, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    limit = np.full(RAYS, np.inf)
    c64, r64 = centres.astype(np.float64), radii.astype(np.float64)

    def ours() -> np.ndarray:  # the index is built per frame, as the spheres move
        return RayIndex(c64, r64).cast(origins, directions, limit)[0]

    def blocks(block: int = 32) -> np.ndarray:  # every sphere against a block of rays at once
        nearest = np.full(RAYS, -1)
        c_term = np.einsum("ij,ij->i", c64, c64) - r64 * r64  # |c|^2 - r^2, per sphere
        for lo in range(0, RAYS, block):
            o, d = origins[lo:lo + block], directions[lo:lo + block]
            oc = o @ c64.T  # (B, N): o . c
            b = (o * d).sum(axis=1)[:, None] - d @ c64.T  # (o - c) . d
            c = (o * o).sum(axis=1)[:, None] - 2 * oc + c_term  # |o - c|^2 - r^2
            disc = b * b - c
            t = -b - np.sqrt(np.maximum(disc, 0))
            t[~((c > 0) & (disc >= 0) & (t >= 0))] = np.inf
            best = np.argmin(t, axis=1)
            nearest[lo:lo + block] = np.where(t[np.arange(len(o)), best] < np.inf, best, -1)
        return nearest

    assert np.array_equal(ours(), blocks())
    index = RayIndex(c64, r64)
    index.cast(origins, directions, limit)
    value = best_time(ours, repeat=7)
    baseline = best_time(blocks, repeat=7)
    record("collision.raycast.10k", value * 1e3, "ms",
           "block-vectorised numpy (32 rays x every sphere per pass)",
           baseline * 1e3, {"rays": RAYS, "spheres": N, "world_m": WORLD, "radii_m": list(RADII),
                            "max_distance": "inf", "tests": index.tests,
                            "hits": int((ours() >= 0).sum()), "includes_index_build": True,
                            "cpus": os.cpu_count()})


if __name__ == "__main__":
    generator = np.random.default_rng(2026)
    bench_broadphase(generator)
    bench_raycast(generator)
