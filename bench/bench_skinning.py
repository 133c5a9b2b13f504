"""Character animation benchmarks: GPU compute skinning against numpy, the batched sampling pass
against one call per skeleton, and a crowd of drawn characters against the per-character CPU
path. Runs on the headless EGL context (llvmpipe here); GPU work is timed until glFinish.

- ``anim.skin.gpu.100k`` / ``anim.skin.gpu.1m``: vertices per second for uploading every
  character's local matrices, the world, palette and mixer passes, and ``glFinish``; Kenney
  characters (1029 vertices, 60 nodes each). Baseline: numpy over the same characters (world
  by level, then the skinning kernel), in the same run.
- ``anim.skin.gpu.morphs.100``: vertices per second of the same GPU frame for 100 blend-shaped
  Blender barbarians (38 meshes, two with blend shapes whose weights the clip animates): the
  effective shape weights computed and uploaded, the passes, ``glFinish``. Baseline: numpy
  (``MeshSkinner``: blend shapes, then skinning) over the same characters, in the same run.
- ``anim.sample.1``: one Kenney character (60 nodes) sampled and posed (local TRS, local and
  world matrices) by the batched pass, microseconds of CPU; baseline ``ClipSampler`` +
  ``Skeleton``. ``.mixamo``: the Mixamo character (83 nodes, dense motion capture keys);
  ``.synthetic``: a 100-node synthetic skeleton.
- ``anim.sample.100`` (and ``.mixamo``, ``.synthetic``): 100 such characters in one pass,
  nodes per CPU-second; baseline one ``ClipSampler.sample`` + ``Skeleton.pose_world`` per
  character.
- ``anim.crowd.100``: frames per second of an App drawing 100 animated Kenney characters
  (spawn_asset, GPU skinning), headless 640x480; baseline the per-character CPU path (each
  character sampled, posed, skinned with numpy and its vertex buffer written on its own).

Every measure is process CPU time (all threads, llvmpipe's too; wall time in the params), so
rates are per CPU-second. Rates (vertices/s, nodes/s, fps) are higher-is-better, so their
``ratio`` is value / baseline (``_common.record``): like every row's, > 1 means sinewy is
faster (8 is 8 times faster).

    .venv/bin/python bench/bench_skinning.py
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

import moderngl
import numpy as np
from _common import SHARED, Timing, best_time, record
from sinewy.anim import Animator, AnimPlugin, MeshSkinner, PoseBatch, Skeleton, spawn_asset
from sinewy.anim.gpu import GpuSkinning
from sinewy.anim.sampling import ClipSampler
from sinewy.anim.stream import SkinnedMeshes
from sinewy.core.app import App
from sinewy.core.assets import Asset, load_asset
from sinewy.core.assets.synthetic import synthetic_asset
from sinewy.core.math import world_matrices
from sinewy.render import Camera3D, Renderer, RenderPlugin, spawn_camera
from sinewy.render.assets import LoadedAsset
from sinewy.render.submesh import VERTEX_FLOATS, MeshData, Submesh, VertexSlot

KENNEY_FBX = SHARED / "assets" / "fbx" / "ufbx" / "maya_kenney_character_7700_binary.fbx"
BARBARIAN_FBX = SHARED / "assets" / "fbx" / "ufbx" / "blender_293_barbarian_7400_binary.fbx"
MIXAMO_FBX = SHARED / "assets" / "fbx" / "mixamo" / "mixamo.fbx"


def shared_machine() -> dict[str, float]:
    """How busy the machine was (these are best-of-N timings on a shared machine)."""
    return {"load_average_1min": round(os.getloadavg()[0], 2), "cpus": os.cpu_count() or 0}


def converted(fbx: Path, folder: Path) -> Path:
    """The shared FBX file ``fbx`` converted into ``folder``."""
    if not fbx.is_file():
        sys.exit(f"bench_skinning: {fbx} is missing (the shared assets)")
    from sinewy.fbx.convert import convert_file

    out = folder / f"{fbx.stem}.snw"
    convert_file(fbx, out)
    return out


def crowd_batch(asset: Asset, count: int) -> tuple[PoseBatch, list[Animator]]:
    """``count`` animators of ``asset`` in one batch, each at its own clip time, posed."""
    clip = asset.clips[0]
    animators = [Animator.for_asset(asset, 0, time=clip.duration * k / count)
                 for k in range(count)]
    batch = PoseBatch(compute_world=False)
    for animator in animators:
        batch.add(animator)
    batch.pose()
    return batch, animators


def gpu_and_numpy(ctx: moderngl.Context, loaded: LoadedAsset, count: int
                  ) -> tuple[float, float]:
    """Best seconds of one GPU skinning frame and of numpy doing the same, ``count``
    characters."""
    asset = loaded.asset
    batch, animators = crowd_batch(asset, count)
    stream = GpuSkinning(ctx)
    stream.layout(batch, [SkinnedMeshes(loaded, a, [VertexSlot(stream)]) for a in animators])

    def gpu() -> None:
        stream.run(batch)
        ctx.finish()

    gpu_s = best_time(gpu, repeat=7)
    stream.release()
    skeleton = Skeleton(asset.nodes)
    kernel = MeshSkinner(asset).kernels[0]
    local = batch.local.reshape(count, len(skeleton), 4, 4)
    world = np.empty_like(local)
    positions = np.empty((count, asset.meshes[0].vertex_count, 3), np.float32)
    normals = np.empty_like(positions)

    def cpu() -> None:
        world_matrices(local, skeleton.parents, skeleton.levels, out=world)
        kernel.skin_world(world, out=positions, normals_out=normals)

    return gpu_s, best_time(cpu, repeat=3)


def bench_gpu_skinning(path: Path) -> None:
    asset = load_asset(path)
    loaded = LoadedAsset(path, asset, [MeshData(mesh) for mesh in asset.meshes])
    ctx = moderngl.create_standalone_context(backend="egl", require=430)
    for name, count in (("anim.skin.gpu.100k", 100), ("anim.skin.gpu.1m", 972)):
        gpu_s, cpu_s = gpu_and_numpy(ctx, loaded, count)
        total = count * asset.meshes[0].vertex_count
        record(name, total / gpu_s, "vertices/s", "numpy world + skinning, same vertices",
               total / cpu_s, {"characters": count, "vertices": total, "gpu_ms": gpu_s * 1e3,
                               "numpy_ms": cpu_s * 1e3, "device": ctx.info["GL_RENDERER"],
                               "goal": 8e7, **shared_machine()})
    ctx.release()


def bench_morphs(path: Path, count: int = 100) -> None:
    asset = load_asset(path)
    loaded = LoadedAsset(path, asset, [MeshData(mesh) for mesh in asset.meshes])
    batch, animators = crowd_batch(asset, count)
    batch.pose()
    ctx = moderngl.create_standalone_context(backend="egl", require=430)
    stream = GpuSkinning(ctx)
    stream.layout(batch, [SkinnedMeshes(loaded, a, [VertexSlot(stream) for _ in asset.meshes])
                          for a in animators])

    def gpu() -> None:
        stream.run(batch)
        ctx.finish()

    gpu_s = best_time(gpu, repeat=7)
    stream.release()
    renderer = ctx.info["GL_RENDERER"]
    ctx.release()
    skinner = MeshSkinner(asset)
    world = batch.world_matrices().reshape(count, len(asset.nodes), 4, 4)
    weights = np.stack([a.weights for a in animators])
    positions, normals = skinner.outputs((count,))
    numpy_s = best_time(lambda: skinner.skin(world, positions, normals, weights), repeat=3)
    total = count * sum(mesh.vertex_count for mesh in asset.meshes)
    shaped = sum(m.vertex_count for m in asset.meshes if m.morph_targets is not None)
    record("anim.skin.gpu.morphs.100", total / gpu_s, "vertices/s",
           "numpy blend shapes + skinning, same vertices", total / numpy_s,
           {"characters": count, "vertices": total, "blend_shaped_vertices": count * shaped,
            "channels": len(animators[0].weights), "gpu_ms": gpu_s * 1e3,
            "numpy_ms": numpy_s * 1e3, "device": renderer, **shared_machine()})


def hundred_node_asset() -> Asset:
    """A 100-node skeleton (98 bones) with a dense 2 s clip of every channel at 30 Hz."""
    return synthetic_asset(vertices=100, bones=98, keys=98 * 3 * 61, clips=1, seed=11)


def bench_sampling(asset: Asset, suffix: str, source: str) -> None:
    """``anim.sample.1{suffix}`` and ``anim.sample.100{suffix}`` on ``asset``'s first clip."""
    clip = asset.clips[0]
    nodes = len(asset.nodes)
    step = 1 / 60
    about = {"file": source, "nodes": nodes, "tracks": clip.track_count,
             "levels": len(asset.nodes.levels), "clip": clip.name}

    one = Animator.for_asset(asset, 0)
    sampler, skeleton = ClipSampler(clip, nodes), Skeleton(asset.nodes)
    pose, clock = skeleton.rest_pose(), [0.0]

    def classic() -> None:
        clock[0] = (clock[0] + step) % clip.duration
        sampler.sample(clock[0], pose)
        skeleton.pose_world(pose)

    single = best_time(lambda: one.advance(step), repeat=9, number=50)
    classic_s = best_time(classic, repeat=9, number=50)
    record(f"anim.sample.1{suffix}", single * 1e6, "us", "ClipSampler + Skeleton.pose_world",
           classic_s * 1e6, {**about, "goal_us": 100, **shared_machine()})

    count = 100
    batch, _ = crowd_batch(asset, count)
    batch.compute_world = True
    samplers = [ClipSampler(clip, nodes) for _ in range(count)]
    skeletons = [Skeleton(asset.nodes) for _ in range(count)]
    poses = [s.rest_pose() for s in skeletons]
    times = [clip.duration * k / count for k in range(count)]

    def per_skeleton() -> None:
        for k in range(count):
            times[k] = (times[k] + step) % clip.duration
            samplers[k].sample(times[k], poses[k])
            skeletons[k].pose_world(poses[k])

    batch_s = best_time(lambda: batch.advance(step), repeat=7, number=5)
    per_s = best_time(per_skeleton, repeat=7, number=5)
    record(f"anim.sample.100{suffix}", count * nodes / batch_s, "nodes/s",
           "one call per skeleton", count * nodes / per_s,
           {**about, "skeletons": count, "pass_ms": batch_s * 1e3, "goal": 4e6,
            **shared_machine()})


class OwnStream:
    """The per-character CPU path's vertex source: one character's skinned vertices, sampled,
    posed, skinned and uploaded on its own every frame (as game code did before spawn_asset)."""

    generation = 0

    def __init__(self, asset: Asset, clip_time: float) -> None:
        self.asset = asset
        self.sampler = ClipSampler(asset.clips[0], len(asset.nodes))
        self.skeleton = Skeleton(asset.nodes)
        self.pose = self.skeleton.rest_pose()
        self.skinner = MeshSkinner(asset)
        self.positions, self.normals = self.skinner.outputs()
        mesh = asset.meshes[0]
        self.stream = np.zeros((mesh.vertex_count, VERTEX_FLOATS), np.float32)
        self.stream[:, 3], self.stream[:, 7] = mesh.uvs[:, 0], mesh.uvs[:, 1]
        self.time = clip_time
        self.buffer: moderngl.Buffer | None = None

    def vertex_buffer(self, ctx: moderngl.Context) -> moderngl.Buffer:
        if self.buffer is None:
            self.buffer = ctx.buffer(reserve=self.stream.nbytes)
        return self.buffer

    def prepare(self, ctx: moderngl.Context, dt: float) -> None:
        self.time = (self.time + dt) % self.asset.clips[0].duration
        self.pose.copy_from(self.skeleton.rest_pose())
        self.sampler.sample(self.time, self.pose)
        world = self.skeleton.pose_world(self.pose)
        self.skinner.skin(world, self.positions, self.normals)
        self.stream[:, 0:3], self.stream[:, 4:7] = self.positions[0], self.normals[0]
        self.vertex_buffer(ctx).write(self.stream)


class PerCharacterPass:
    """Renderer pass running every ``OwnStream`` in turn."""

    def __init__(self, streams: list[OwnStream], dt: float) -> None:
        self.streams, self.dt = streams, dt

    def prepare(self, ctx: moderngl.Context) -> None:
        for stream in self.streams:
            stream.prepare(ctx, self.dt)

    def draw(self, ctx: moderngl.Context, view_projection: object, light: object) -> int:
        return 0

    def release(self, ctx: moderngl.Context) -> None:
        for stream in self.streams:
            if stream.buffer is not None:
                stream.buffer.release()


def crowd_fps(path: Path, *, per_character: bool, skinning: str = "gpu", count: int = 100,
              frames: int = 20) -> Timing:
    """Frames per CPU-second (each frame until glFinish), best of 3 rounds, of ``count`` drawn
    characters."""
    from sinewy.render.transform import Transform

    app = App([RenderPlugin(640, 480, headless=True), AnimPlugin(skinning=skinning)],
              headless=True)
    spawn_camera(app, Camera3D(far=500.0), position=(0.0, 25.0, 60.0), target=(0.0, 0.0, -10.0))
    positions = [((k % 10) * 4.0 - 18.0, 0.0, -(k // 10) * 4.0) for k in range(count)]
    streams = []
    if per_character:
        asset = load_asset(path)
        mesh = MeshData(asset.meshes[0])
        for k, position in enumerate(positions):
            stream = OwnStream(asset, asset.clips[0].duration * k / count)
            streams.append(stream)
            app.spawn(Transform(position), Submesh(mesh, 0, vertices=VertexSlot(stream)))
    else:
        duration = load_asset(path).clips[0].duration
        for k, position in enumerate(positions):
            spawn_asset(app, path, position=position, clip=0, time=duration * k / count)
    app.update()
    renderer = app.resource(Renderer)
    if per_character:
        renderer.drawers.insert(0, PerCharacterPass(streams, app.time.fixed_dt))
    def finish() -> None:
        with renderer.context.use():
            renderer.context.ctx.finish()

    frame = best_time(lambda: (app.update(), finish()), repeat=3, number=frames, setup=finish)
    app.shutdown()
    return 1.0 / frame


def bench_crowd(path: Path) -> None:
    ours = crowd_fps(path, per_character=False)
    batched_cpu = crowd_fps(path, per_character=False, skinning="cpu")
    per_character = crowd_fps(path, per_character=True)
    record("anim.crowd.100", ours, "fps", "the batched numpy path (skinning='cpu')",
           batched_cpu, {"characters": 100, "size": "640x480", "skinning": "gpu",
                         "per_character_cpu_path_fps": float(per_character),
                         "fps_is": "frames per CPU-second", **shared_machine()})


def main() -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = converted(KENNEY_FBX, Path(folder))
        bench_gpu_skinning(path)
        bench_morphs(converted(BARBARIAN_FBX, Path(folder)))
        bench_sampling(load_asset(path), "", KENNEY_FBX.name)
        bench_sampling(load_asset(converted(MIXAMO_FBX, Path(folder))), ".mixamo",
                       MIXAMO_FBX.name)
        bench_sampling(hundred_node_asset(), ".synthetic", "synthetic 100-node skeleton")
        bench_crowd(path)


if __name__ == "__main__":
    main()
