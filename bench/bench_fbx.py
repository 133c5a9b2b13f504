"""FBX conversion benchmarks: ``fbx.convert.kenney`` and ``fbx.convert.mixamo``.

- ``fbx.convert.kenney``: end-to-end ``convert_file`` of ufbx/maya_kenney_character_7700_binary.fbx
  with default options (reader child process, extraction, reduction, atomic write), against
  ufbx's own load of the same file in a fresh interpreter (``python -c "import ufbx;
  ufbx.load_file(...)"``), the cheapest isolated read there is. Goal: <= 0.5 s.
- ``fbx.convert.mixamo``: ``convert_file`` of mixamo/mixamo.fbx (16.8 s of motion capture, 83
  nodes, 28k vertices) in process, against the same conversion with the key reduction of before
  (``_baseline_reducer``: the reducer of commit a95e956, read from git history) in its place:
  the same reader child, the old ``reduce_clip`` on each clip, the asset written without its
  clips (the old clips do not fit the current format). Goal: <= 0.5 s in process (where the
  time goes in the row's params).
- ``fbx.convert.mixamo.process``: the whole ``sinewy-fbx convert`` process, against its goal of
  1.0 s (ratio >= 1: met). Every figure is CPU time (the reader child's included).

This workspace sets PYTHONDONTWRITEBYTECODE and its virtualenv holds no bytecode, so every fresh
interpreter compiles numpy from source (~0.3 s here). The measure is taken as an installed
package runs: with bytecode caches (kept under build/pycache via PYTHONPYCACHEPREFIX, the
virtualenv is not touched); the figure without caches is in the row's params. The machine is
shared: every figure is the best of several runs.
"""

from __future__ import annotations

import cProfile
import os
import pstats
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from _baseline_reducer import BASELINE_COMMIT, load
from _common import ROOT, SHARED, best_time, record
from sinewy.core.assets import load_asset, write_asset
from sinewy.fbx.adapter import extract, read_scene
from sinewy.fbx.convert import convert_file
from sinewy.offline.reduce import reduce_clip
from sinewy.offline.skins import top_influences
from sinewy.offline.worker import run_isolated

FBX = SHARED / "assets" / "fbx"
KENNEY = FBX / "ufbx" / "maya_kenney_character_7700_binary.fbx"
MIXAMO = FBX / "mixamo" / "mixamo.fbx"
LOAD = "import sys, ufbx; ufbx.load_file(sys.argv[1])"
#: Where the reader child's time goes (cumulative seconds of these functions, in process).
_STEPS = {"ufbx load": "load", "nodes": "_read_nodes", "meshes and skins": "read_mesh",
          "clips (bake and resample)": "read_clips", "of which bake_anim": "bake_anim",
          "of which the extrapolation check": "_extrapolated_nodes"}


def _measure(out: Path) -> dict[str, float]:
    return {
        "convert": best_time(lambda: convert_file(KENNEY, out), repeat=5),
        "ufbx_load": best_time(lambda: subprocess.run([sys.executable, "-c", LOAD, str(KENNEY)],
                                                      check=True), repeat=5),
        "child_start": best_time(lambda: run_isolated(len, "", label="empty"), repeat=5),
    }


def _with_caches() -> None:
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
    os.environ["PYTHONPYCACHEPREFIX"] = str(ROOT / "build" / "pycache")


def kenney(folder: Path) -> None:
    out = folder / "kenney.snw"
    uncached = _measure(out)
    _with_caches()
    convert_file(KENNEY, out)  # fills the caches
    cached = _measure(out)
    size = out.stat().st_size
    print(f"without bytecode caches: convert {uncached['convert']:.3f} s, ufbx load "
          f"{uncached['ufbx_load']:.3f} s, empty reader child {uncached['child_start']:.3f} s")
    print(f"with bytecode caches:    convert {cached['convert']:.3f} s, ufbx load "
          f"{cached['ufbx_load']:.3f} s, empty reader child {cached['child_start']:.3f} s")
    record("fbx.convert.kenney", cached["convert"], "s", "ufbx load in a fresh interpreter",
           cached["ufbx_load"],
           {"file": KENNEY.name, "max_error_mm": 0.1, "influences": 4, "snw_bytes": size,
            "fbx_bytes": KENNEY.stat().st_size, "goal_s": 0.5,
            "reader_child_start_s": cached["child_start"],
            "without_bytecode_caches": uncached})


def _extraction_profile() -> dict[str, float]:
    """CPU seconds of each step of the reader's extraction of mixamo.fbx, run in process."""
    profile = cProfile.Profile()
    start = time.process_time()
    profile.runcall(extract, str(MIXAMO))
    total = time.process_time() - start
    stats = pstats.Stats(profile).stats
    out = {"extract (in process, profiled)": total}
    for label, function in _STEPS.items():
        out[label] = sum(row[3] for (_, _, name), row in stats.items()
                         if name == function or name.endswith(f".{function}>"))
    return {k: round(v, 4) for k, v in out.items()}


def mixamo(folder: Path) -> None:
    baseline = load()
    out = folder / "mixamo.snw"
    raw = read_scene(MIXAMO)
    times = {
        "convert": best_time(lambda: convert_file(MIXAMO, out), repeat=3),
        "read (reader child)": best_time(lambda: read_scene(MIXAMO), repeat=3),
        "reduce": best_time(lambda: [reduce_clip(c, raw.nodes) for c in raw.clips], repeat=3),
    }
    convert_file(MIXAMO, out)
    without_clips = replace(load_asset(out), clips=[])

    def before() -> None:
        scene = read_scene(MIXAMO)
        [top_influences(skin, 4) for skin in scene.skins]
        for clip in scene.clips:
            baseline.reduce_clip(clip, scene.nodes)
        write_asset(folder / "before.snw", without_clips)

    times["convert before"] = best_time(before, repeat=2)
    times["reduce before"] = best_time(
        lambda: [baseline.reduce_clip(c, raw.nodes) for c in raw.clips], repeat=2)
    _with_caches()
    command = [str(Path(sys.executable).parent / "sinewy-fbx"), "convert", str(MIXAMO), "-o",
               str(folder / "process.snw")]
    subprocess.run(command, check=True, capture_output=True)  # fills the caches
    process = best_time(lambda: (folder / "process.snw").unlink(missing_ok=True)
                        or subprocess.run(command, check=True, capture_output=True), repeat=3)
    profile = _extraction_profile()
    for name, seconds in {**times, "process": process}.items():
        print(f"  {name:28s} {seconds:8.3f} s")
    print("  reader extraction, in process:", profile)
    record("fbx.convert.mixamo", times["convert"], "s",
           f"the same conversion with the key reduction of {BASELINE_COMMIT}",
           times["convert before"],
           {"file": MIXAMO.name, "max_error_mm": 0.1, "goal_in_process_s": 0.5,
            "goal_process_s": 1.0, "sinewy_fbx_convert_process_s": process,
            "parts_s": times, "extraction_profile_s": profile,
            "snw_bytes": out.stat().st_size, "fbx_bytes": MIXAMO.stat().st_size,
            "machine": "shared 2-core machine, best of 2-3 runs"})
    record("fbx.convert.mixamo.process", process, "s", "the goal (a whole process)", 1.0,
           {"command": "sinewy-fbx convert mixamo.fbx -o OUT.snw", "bytecode_caches": True,
            "in_process_s": float(times["convert"]),
            "measures": "CPU time of the whole process and its reader child"})


def main() -> None:
    if not KENNEY.is_file():
        print(f"skipped: {KENNEY} not found")
        return
    with tempfile.TemporaryDirectory() as folder:
        kenney(Path(folder))
        if MIXAMO.is_file():
            mixamo(Path(folder))
        else:
            print(f"skipped fbx.convert.mixamo: {MIXAMO} not found")


if __name__ == "__main__":
    main()
