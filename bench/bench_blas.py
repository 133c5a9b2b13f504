"""BLAS threads: the engine's small products with BLAS pinned to one thread (what ``App`` and the
converter do, ``sinewy.core.blas``) against numpy's default of one thread per core, in CPU time
in the same process. The same calls run on both sides; only the thread count differs.

- ``blas.trs_compose``: ``trs_compose`` of 506 x 83 rows (100 Mixamo-sized characters and more),
  ms of CPU per call.
- ``blas.sample.100``: ``PoseBatch.advance`` of 100 Kenney characters (sampling, TRS, world
  matrices), nodes per CPU-second.
- ``blas.reduce.mixamo``: the key reduction of every clip of mixamo.fbx (the converter's work
  after the reader), CPU seconds.

    .venv/bin/python bench/bench_blas.py
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
from _common import SHARED, best_time, record
from sinewy.core.blas import pin_blas_threads
from sinewy.core.math import quat_normalize, trs_compose
from threadpoolctl import threadpool_limits

FBX = SHARED / "assets" / "fbx"
KENNEY = FBX / "ufbx" / "maya_kenney_character_7700_binary.fbx"
MIXAMO = FBX / "mixamo" / "mixamo.fbx"
DEFAULT_THREADS = os.cpu_count() or 1  # numpy's OpenBLAS default: one per core


def both(fn, **timing) -> tuple[float, float]:
    """(pinned, default threads) CPU seconds per call of ``fn``."""
    pin_blas_threads(1)
    fn()
    pinned = best_time(fn, **timing)
    with threadpool_limits(limits=DEFAULT_THREADS, user_api="blas"):
        fn()
        default = best_time(fn, **timing)
    return pinned, default


def params(**extra: object) -> dict[str, object]:
    return {"threads_pinned": 1, "threads_default": DEFAULT_THREADS, **extra}


def bench_trs() -> None:
    n = 506 * 83
    rng = np.random.default_rng(1)
    t = rng.normal(size=(n, 3)).astype(np.float32)
    q = quat_normalize(rng.normal(size=(n, 4)).astype(np.float32))
    s = np.ones((n, 3), np.float32)
    out = np.empty((n, 4, 4), np.float32)
    pinned, default = both(lambda: trs_compose(t, q, s, out=out), repeat=9, number=10)
    record("blas.trs_compose", pinned * 1e3, "ms", f"BLAS at {DEFAULT_THREADS} threads",
           default * 1e3, params(rows=n))


def bench_sample(folder: Path) -> None:
    from sinewy.anim import Animator, PoseBatch
    from sinewy.core.assets import load_asset
    from sinewy.fbx.convert import convert_file

    path = folder / "kenney.snw"
    convert_file(KENNEY, path)
    asset = load_asset(path)
    count, clip = 100, asset.clips[0]
    batch = PoseBatch()
    for k in range(count):
        batch.add(Animator.for_asset(asset, 0, time=clip.duration * k / count))
    nodes = count * len(asset.nodes)
    pinned, default = both(lambda: batch.advance(1 / 60), repeat=7, number=10)
    record("blas.sample.100", nodes / pinned, "nodes/s", f"BLAS at {DEFAULT_THREADS} threads",
           nodes / default, params(characters=count, nodes=nodes, file=KENNEY.name))


def bench_reduce() -> None:
    from sinewy.fbx.adapter import read_scene
    from sinewy.offline.reduce import reduce_clip

    raw = read_scene(MIXAMO)
    pinned, default = both(lambda: [reduce_clip(c, raw.nodes) for c in raw.clips], repeat=3)
    record("blas.reduce.mixamo", pinned, "s", f"BLAS at {DEFAULT_THREADS} threads", default,
           params(file=MIXAMO.name, clips=len(raw.clips)))


def main() -> None:
    bench_trs()
    if not KENNEY.is_file():
        print(f"skipped blas.sample.100 and blas.reduce.mixamo: {KENNEY} not found")
        return
    with tempfile.TemporaryDirectory() as folder:
        bench_sample(Path(folder))
    if MIXAMO.is_file():
        bench_reduce()


if __name__ == "__main__":
    main()
