"""Clip compression at the default bound, over the shared animated FBX files.

- ``anim.size_ratio``: raw float32 TRS bytes (nodes x frames x 10 floats x 4 bytes) / stored
  clip track bytes, all clips together. Higher is better: the row stores our ratio as ``value``
  and ACL's 11.1:1 (which broke the 0.1 mm bound on 4 clips) as ``baseline_value``, so the
  row's ``ratio`` column is inverted for this measure (< 1 means better than ACL).
- ``anim.max_error``: the largest error in mm over those clips (virtual vertices 3 cm from each
  node, model space) of the reduced clip against the unreduced one, both sampled through the
  runtime (``ClipSampler``) at every frame; baseline: the 0.1 mm bound.

Also printed, not recorded: per-clip figures, and what top-4 weights and key reduction cost
against the authoring tools' reference frames.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
from _common import ROOT, SHARED, best_time, record
from sinewy.anim.cli import find_clip, pose_asset, to_source_space
from sinewy.anim.pose import Skeleton
from sinewy.anim.sampling import ClipSampler, Pose
from sinewy.anim.skinning import mesh_positions
from sinewy.core.assets import Asset, Skin, load_asset
from sinewy.fbx.adapter import read_scene
from sinewy.fbx.convert import convert_file
from sinewy.fbx.reduce import clip_bytes, model_space_error, reduce_clip

sys.path.insert(0, str(ROOT / "tests"))  # the reference-frame reader is a test helper
from reference_frames import corner_errors, read_obj, reference_frames

FBX = SHARED / "assets" / "fbx"
FILES = [
    "ufbx/maya_kenney_character_7700_binary.fbx",
    "ufbx/blender_279_sausage_7400_binary.fbx",
    "ufbx/maya_slime_7500_ascii.fbx",
    "assimp/huesitos.fbx",
    "assimp/animation_with_skeleton.fbx",
    "ufbx/blender_293_barbarian_7400_binary.fbx",
]
BOUND_MM = 0.1


def every_frame(asset: Asset, index: int) -> tuple[np.ndarray, ...]:
    clip = asset.clips[index]
    sampler = ClipSampler(clip, len(asset.nodes))
    pose = Pose.rest(asset.nodes)
    rows: tuple[list, list, list] = ([], [], [])
    for f in range(round(clip.duration * clip.sample_rate) + 1):
        sampler.sample(f / clip.sample_rate, pose)
        for out, values in zip(rows, (pose.translation, pose.rotation, pose.scale), strict=True):
            out.append(values.copy())
    return tuple(np.stack(r) for r in rows)


def compression(folder: Path) -> None:
    raw_bytes = stored_bytes = 0
    worst = 0.0
    print(f"{'clip':44s} {'frames':>6s} {'nodes':>5s} {'tracks':>6s} {'rot-only':>8s} "
          f"{'keys in':>7s} {'keys out':>8s} {'raw B':>7s} {'stored B':>8s} {'ratio':>6s} "
          f"{'err mm':>7s}")
    for name in FILES:
        exact_path, reduced_path = folder / "exact.snw", folder / "reduced.snw"
        convert_file(FBX / name, exact_path, max_error_mm=0.0, quantise=False)
        report = convert_file(FBX / name, reduced_path)
        exact, reduced = load_asset(exact_path), load_asset(reduced_path)
        for index, clip in enumerate(reduced.clips):
            figures = report["clips"][index]
            frames = round(clip.duration * clip.sample_rate) + 1
            raw = frames * len(reduced.nodes) * 10 * 4
            stored = clip_bytes(clip)
            error = float(model_space_error(exact.nodes, every_frame(exact, index),
                                            every_frame(reduced, index)).max() * 1000)
            raw_bytes += raw
            stored_bytes += stored
            worst = max(worst, error)
            label = f"{Path(name).stem[:28]}:{clip.name}"[:44]
            print(f"{label:44s} {frames:6d} {len(reduced.nodes):5d} {clip.track_count:6d} "
                  f"{figures['rotation_only']:8d} {figures['keys_in']:7d} "
                  f"{int(clip.key_offset[-1]):8d} {raw:7d} {stored:8d} {raw / stored:6.2f} "
                  f"{error:7.4f}")
    ratio = raw_bytes / stored_bytes
    print(f"all clips: {raw_bytes} raw bytes / {stored_bytes} stored = {ratio:.2f}:1, "
          f"max error {worst:.4f} mm")
    params = {"files": FILES, "bound_mm": BOUND_MM, "shell_mm": 30.0,
              "raw_bytes": raw_bytes, "stored_bytes": stored_bytes,
              "note": "higher is better; baseline ACL 11.1:1 broke the bound on 4 clips"}
    record("anim.size_ratio", ratio, "x", "acl", 11.1, params)
    record("anim.max_error", worst, "mm", "bound", BOUND_MM,
           {"files": FILES, "shell_mm": 30.0, "measured": "runtime sampling, every frame"})


def _all_influences(fbx: Path) -> Asset:
    """The file as the adapter reads it, every skin influence kept (an in-memory Asset)."""
    raw = read_scene(fbx)
    skins = [Skin(s.mesh, s.joints, s.weights, s.bones, s.inverse_bind) for s in raw.skins]
    clips = [reduce_clip(c, raw.nodes, max_error_mm=0.0)[0] for c in raw.clips]
    return Asset(raw.nodes, raw.meshes, skins, clips, raw.metadata)


def reference_costs(folder: Path) -> None:
    """Per reference frame: error (source units) with every influence (lossless), with the top 4
    (lossless), and with the top 4 at the default bound."""
    print(f"\n{'reference frame':62s} {'tol':>6s} {'all infl':>9s} {'top 4':>9s} "
          f"{'4+reduce':>9s}")
    converted: dict[tuple, Asset] = {}
    worst = [0.0, 0.0, 0.0]
    for frame in reference_frames(FBX):
        if frame.stack is None:
            continue
        errors = []
        for variant in ("all", 0.0, BOUND_MM):
            key = (frame.fbx, variant)
            if key not in converted:
                if variant == "all":
                    converted[key] = _all_influences(frame.fbx)
                else:
                    out = folder / f"{len(converted)}.snw"
                    convert_file(frame.fbx, out, max_error_mm=variant, quantise=variant > 0,
                                 corner_map=True)
                    converted[key] = load_asset(out)
            asset = converted[key]
            clip = find_clip(asset, frame.stack or None)
            positions = to_source_space(asset, pose_asset(asset, clip,
                                                          frame.time - clip.start_time))
            errors.append(max(corner_errors(asset, positions, read_obj(frame.obj)).values()))
        worst = [max(w, e) for w, e in zip(worst, errors, strict=True)]
        tolerance = read_obj(frame.obj).tolerance
        print(f"{frame.id:62s} {tolerance:6.3f} {errors[0]:9.2e} {errors[1]:9.2e} "
              f"{errors[2]:9.2e}")
    print(f"{'largest':62s} {'':6s} {worst[0]:9.2e} {worst[1]:9.2e} {worst[2]:9.2e}")


def _frame_seconds(asset: Asset) -> float:
    """Best time of one playback frame on the CPU: sample the first clip, pose, skin."""
    clip = asset.clips[0]
    skeleton = Skeleton(asset.nodes)
    sampler = ClipSampler(clip, len(skeleton))
    pose = skeleton.rest_pose()
    clock = [0.0]

    def one_frame() -> None:
        clock[0] = (clock[0] + 1 / 60) % max(clip.duration, 1e-9)
        mesh_positions(asset, skeleton.pose_world(sampler.sample(clock[0], pose)))

    return best_time(one_frame, repeat=5, number=20)


def top4_cost(folder: Path) -> None:
    """Largest vertex displacement (mm, engine space) of top-4 against every influence, over
    every frame of every clip, and the CPU time of one frame (sample, pose, skin)."""
    print()
    for name in FILES:
        full = _all_influences(FBX / name)
        out = folder / "top4.snw"
        convert_file(FBX / name, out, max_error_mm=0.0, quantise=False)
        top4 = load_asset(out)
        most = max((s.weights.shape[1] for s in full.skins), default=0)
        worst = 0.0
        for index, clip in enumerate(top4.clips):
            for f in range(round(clip.duration * clip.sample_rate) + 1):
                t = f / clip.sample_rate
                a = pose_asset(full, full.clips[index], t)
                b = pose_asset(top4, clip, t)
                worst = max([worst, *(float(np.linalg.norm(x - y, axis=1).max(initial=0))
                                      for x, y in zip(a, b, strict=True))])
        seconds = _frame_seconds(top4)
        vertices = np.concatenate(pose_asset(top4, None, 0.0))
        extent = float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))
        print(f"{Path(name).stem:40s} influences <= {most}: top-4 moves vertices by up to "
              f"{worst * 1000:.4f} mm (model {extent:.2f} m across); one CPU frame "
              f"({len(top4.nodes)} nodes, {len(vertices)} vertices) {seconds * 1e6:.0f} us")


def main() -> int:
    if not FBX.is_dir():
        print(f"shared FBX assets not found at {FBX}", file=sys.stderr)
        return 1
    with tempfile.TemporaryDirectory() as folder:
        compression(Path(folder))
        reference_costs(Path(folder))
        top4_cost(Path(folder))
    return 0


if __name__ == "__main__":
    sys.exit(main())
