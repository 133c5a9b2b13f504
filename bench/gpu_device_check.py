"""GPU skinning on a real GPU (run it where one is lent; llvmpipe misses both goals by design):
``anim.skin.gpu.1m`` >= 1e9 vertices/s, and a frame of 100 Kenney characters (pose the batch,
upload, world, palette and mixer passes, glFinish) <= 1 ms of process CPU time. Prints one JSON
line with the device, the figures and whether each goal is met; exits 1 if one is not.

    .venv/bin/python bench/gpu_device_check.py
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import moderngl
from _common import best_time
from bench_skinning import KENNEY_FBX, converted, crowd_batch
from sinewy.anim.gpu import GpuSkinning
from sinewy.anim.stream import SkinnedMeshes
from sinewy.core.assets import load_asset
from sinewy.render.assets import LoadedAsset
from sinewy.render.submesh import MeshData, VertexSlot


def frame_times(ctx: moderngl.Context, loaded: LoadedAsset, count: int) -> tuple[float, float]:
    """(wall seconds of the GPU passes until glFinish, CPU seconds of a whole frame)."""
    batch, animators = crowd_batch(loaded.asset, count)
    stream = GpuSkinning(ctx)
    stream.layout(batch, [SkinnedMeshes(loaded, a, [VertexSlot(stream)]) for a in animators])

    def gpu() -> None:
        stream.run(batch)
        ctx.finish()

    def frame() -> None:
        batch.advance(1 / 60)
        gpu()

    passes = best_time(gpu, repeat=20, number=5)
    whole = best_time(frame, repeat=20, number=5)
    stream.release()
    return passes.wall, float(whole)


def main() -> int:
    with tempfile.TemporaryDirectory() as folder:
        path = converted(KENNEY_FBX, Path(folder))
        asset = load_asset(path)
        loaded = LoadedAsset(path, asset, [MeshData(mesh) for mesh in asset.meshes])
        ctx = moderngl.create_standalone_context(backend="egl", require=430)
        vertices = asset.meshes[0].vertex_count
        gpu_s, _ = frame_times(ctx, loaded, 972)
        _, frame_cpu_s = frame_times(ctx, loaded, 100)
        result = {"device": ctx.info["GL_RENDERER"], "vertices_per_s_1m": 972 * vertices / gpu_s,
                  "frame_cpu_ms_100": frame_cpu_s * 1e3}
        result["goals_met"] = {"vertices_per_s >= 1e9": result["vertices_per_s_1m"] >= 1e9,
                               "frame_cpu_ms <= 1": result["frame_cpu_ms_100"] <= 1.0}
        ctx.release()
    print(json.dumps(result))
    return 0 if all(result["goals_met"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
