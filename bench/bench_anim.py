"""Clip compression at the default bound, measured independently of the reducer.

Each converted clip is played through the runtime (``ClipSampler``) at every frame and compared
by ``tests/clip_error.py`` (separate code: ACL's virtual-vertex error, 3 cm from each node, model
space) with the raw keys the FBX reader baked.

- ``anim.size_ratio`` (every clip of the shared animated files) and ``anim.size_ratio.mixamo``:
  stored clip bytes over raw float32 TRS bytes (frames x nodes x 10 x 4), all clips together;
  lower is better. Baseline: ACL inside the same bound, from the recorded run of
  ``bench/acl_results.json`` (what was run, version, settings; ACL's default figures, which
  break the bound on some clips, are in the params). So the row's ratio is ACL's size over ours:
  > 1 means we store less, as in every other row.
- ``anim.max_error`` and ``anim.max_error.mixamo``: the largest error in mm over those clips;
  baseline: the 0.1 mm bound (ratio > 1: within it). The Mixamo row also gives, in its params,
  the largest distance of a skinned vertex from the lossless conversion's at any frame.

Also printed, not recorded: the per-clip table (raw -> stored bytes, ratio, error, ACL), and what
top-4 weights and key reduction cost against the authoring tools' reference frames.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import numpy as np
from _common import ROOT, SHARED, best_time, record
from clip_error import frame_errors, skinned_gap
from clip_playback import played
from reference_frames import corner_errors, read_obj, reference_frames
from sinewy.anim.cli import find_clip, pose_asset, to_source_space
from sinewy.anim.pose import Skeleton
from sinewy.anim.sampling import ClipSampler
from sinewy.anim.skinning import mesh_positions
from sinewy.core.assets import Asset, Skin, load_asset
from sinewy.core.assets.clipcodec import storage_layout
from sinewy.fbx.adapter import read_scene
from sinewy.fbx.convert import convert_file
from sinewy.offline.reduce import reduce_clip

FBX = SHARED / "assets" / "fbx"
FILES = [
    "ufbx/maya_kenney_character_7700_binary.fbx",
    "ufbx/blender_293_barbarian_7400_binary.fbx",
    "ufbx/blender_279_sausage_7400_binary.fbx",
    "ufbx/blender_279_sausage_6100_ascii.fbx",
    "ufbx/maya_game_sausage_7500_binary_combined.fbx",
    "ufbx/maya_game_sausage_6100_binary_combined.fbx",
    "ufbx/max7_skin_5000_binary.fbx",
    "ufbx/max2009_cube_anim_5800_binary.fbx",
    "ufbx/maya_slime_7500_ascii.fbx",
    "ufbx/maya_pivot_offset_7700_binary.fbx",
    "ufbx/maya_child_pivots_7700_ascii.fbx",
    "ufbx/maya_zero_scale_pivot_7700_binary.fbx",
    "assimp/huesitos.fbx",
    "assimp/animation_with_skeleton.fbx",
]
MIXAMO = ["mixamo/Idle.fbx", "mixamo/mixamo.fbx"]
BOUND_MM = 0.1
ACL_RESULTS = Path(__file__).parent / "acl_results.json"


def _acl() -> tuple[dict[tuple[str, str], dict], dict]:
    data = json.loads(ACL_RESULTS.read_text())
    return {(row["file"], row["clip"]): row for row in data["clips"]}, data


def compression(folder: Path, files: list[str], suffix: str) -> None:
    acl, run = _acl()
    totals = {"raw": 0, "stored": 0, "acl": 0, "acl_default": 0}
    worst, worst_acl_default, skin_gap = 0.0, 0.0, 0.0
    print(f"{'clip':44s} {'frames':>6s} {'nodes':>5s} {'tracks':>6s} {'keys':>6s} {'raw B':>8s} "
          f"{'stored B':>8s} {'ratio':>6s} {'err mm':>7s} {'ACL':>6s} {'ACL mm':>7s} "
          f"{'ACL<=0.1':>8s}")
    for name in files:
        reduced_path, exact_path = folder / "reduced.snw", folder / "exact.snw"
        convert_file(FBX / name, reduced_path)
        reduced = load_asset(reduced_path)
        raw = read_scene(FBX / name)
        nodes = reduced.nodes
        rest = (nodes.translation, nodes.rotation, nodes.scale)
        if name in MIXAMO:
            convert_file(FBX / name, exact_path, max_error_mm=0.0, quantise=False)
            exact = load_asset(exact_path)
        for index, (clip, raw_clip) in enumerate(zip(reduced.clips, raw.clips, strict=True)):
            frames, stored = clip.frames, clip.stored_bytes
            raw_bytes = frames * len(nodes) * 10 * 4
            reference = (raw_clip.translation, raw_clip.rotation, raw_clip.scale)
            error = float(frame_errors(nodes.parents, rest, reference,
                                       played(clip, nodes)).max()) * 1000
            if name in MIXAMO:
                skin_gap = max(skin_gap, skinned_gap(reduced, played(exact.clips[index], nodes),
                                                     played(clip, nodes)) * 1000)
            row = acl[name, clip.name]
            totals["raw"] += raw_bytes
            totals["stored"] += stored
            totals["acl"] += row["within_bound"]["bytes"]
            totals["acl_default"] += row["default"]["bytes"]
            worst = max(worst, error)
            worst_acl_default = max(worst_acl_default, row["default"]["max_error_mm"])
            label = f"{Path(name).stem[:28]}:{clip.name}"[:44]
            print(f"{label:44s} {frames:6d} {len(nodes):5d} {clip.track_count:6d} "
                  f"{int(storage_layout(clip).key_offset[-1]):6d} {raw_bytes:8d} {stored:8d} "
                  f"{f'{raw_bytes / stored:6.2f}' if stored else '  none'} {error:7.4f} "
                  f"{raw_bytes / row['default']['bytes']:6.2f} "
                  f"{row['default']['max_error_mm']:7.4f} "
                  f"{raw_bytes / row['within_bound']['bytes']:8.2f}")
    ratio = totals["raw"] / totals["stored"]
    print(f"all: {totals['raw']} raw bytes / {totals['stored']} stored = {ratio:.2f}:1, max error "
          f"{worst:.4f} mm; ACL inside the bound {totals['raw'] / totals['acl']:.2f}:1, ACL "
          f"default {totals['raw'] / totals['acl_default']:.2f}:1 at up to "
          f"{worst_acl_default:.4f} mm")
    params = {"files": files, "bound_mm": BOUND_MM, "shell_mm": 30.0, "raw_bytes": totals["raw"],
              "stored_bytes": totals["stored"], "compression": f"{ratio:.2f}:1",
              "acl_run": str(ACL_RESULTS.relative_to(ROOT)), "acl_version": run["acl"]["version"],
              "acl_commit": run["acl"]["commit"], "acl_settings": run["settings"],
              "acl_within_bound_bytes": totals["acl"],
              "acl_within_bound_compression": f"{totals['raw'] / totals['acl']:.2f}:1",
              "acl_default_bytes": totals["acl_default"],
              "acl_default_compression": f"{totals['raw'] / totals['acl_default']:.2f}:1",
              "acl_default_max_error_mm": worst_acl_default,
              "measured": "runtime sampling at every frame against the raw keys, "
                          "tests/clip_error.py"}
    record(f"anim.size_ratio{suffix}", totals["stored"] / totals["raw"], "stored/raw",
           "ACL inside the bound (recorded run)", totals["acl"] / totals["raw"], params)
    extra = {"skinned_vertex_gap_mm": skin_gap} if suffix else {}
    record(f"anim.max_error{suffix}", worst, "mm", "bound", BOUND_MM,
           {"files": files, "shell_mm": 30.0, "measured": params["measured"], **extra})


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
        compression(Path(folder), FILES, "")
        if (FBX / MIXAMO[0]).is_file():
            compression(Path(folder), MIXAMO, ".mixamo")
        reference_costs(Path(folder))
        top4_cost(Path(folder))
    return 0


if __name__ == "__main__":
    sys.exit(main())
