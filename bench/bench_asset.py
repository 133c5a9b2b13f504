"""Opening a converted .snw asset (one read + validated numpy views of every array) against
parsing its FBX with ufbx, and a synthetic asset of a large character's size against numpy's
.npz. The Kenney row also records the floor of the open: reading the file, and the crc32s.

ufbx 0.0.5 is memory-unsafe (docs: ../shared/docs/ufbx.md), so its parse is timed inside a
child process (best of N ``ufbx.load_file`` calls, scenes never freed) and reported back.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import zlib
from pathlib import Path

import numpy as np
from _common import SHARED, best_time, record
from sinewy.core.assets import load_asset, read_sections, write_asset
from sinewy.core.assets.clipcodec import storage_layout
from sinewy.core.assets.synthetic import synthetic_asset

KENNEY = SHARED / "assets" / "fbx" / "ufbx" / "maya_kenney_character_7700_binary.fbx"
REPEAT = 50

UFBX_CHILD = """
import json, sys, time
import ufbx
path, repeat = sys.argv[1], int(sys.argv[2])
scenes, best = [], float("inf")
for _ in range(repeat):
    start = time.process_time()
    scenes.append(ufbx.load_file(path))  # kept alive: freeing scenes is unsafe in 0.0.5
    best = min(best, time.process_time() - start)
print(json.dumps({"best_s": best}))
"""


def _keys(asset) -> int:
    """Stored keys over all clips."""
    return sum(int(storage_layout(c).key_offset[-1]) for c in asset.clips)


def ufbx_parse_time(path: Path, repeat: int = 10) -> float:
    """Best CPU time of ``ufbx.load_file(path)``, measured in a child process."""
    done = subprocess.run([sys.executable, "-c", UFBX_CHILD, str(path), str(repeat)],
                          capture_output=True, text=True, timeout=300, check=False)
    if done.returncode:
        raise RuntimeError(f"ufbx child failed ({done.returncode}): {done.stderr.strip()}")
    return json.loads(done.stdout.splitlines()[-1])["best_s"]


def open_times(path: Path) -> tuple[float, float]:
    """Best open time with checksums verified (the default) and without."""
    load_asset(path)
    return (best_time(lambda: load_asset(path), repeat=REPEAT),
            best_time(lambda: load_asset(path, verify=False), repeat=REPEAT))


def floor_times(path: Path) -> dict[str, float]:
    """What no reader of this design can skip: reading the file into memory of its own (one
    read, so that later changes to the file cannot reach the asset), and the crc32 of every
    section payload."""
    spans = [(s.offset, s.offset + s.size) for s in read_sections(path)]
    data = path.read_bytes()
    with memoryview(data) as whole:
        crcs = best_time(lambda: [zlib.crc32(whole[a:b]) for a, b in spans], repeat=REPEAT)
    return {"read_s": best_time(path.read_bytes, repeat=REPEAT), "checksums_s": crcs}


def bench_kenney(folder: Path) -> None:
    try:
        from sinewy.fbx.convert import convert_file
    except ImportError as error:
        print(f"asset.open.kenney skipped: the converter is not importable ({error})")
        return
    if not KENNEY.is_file():
        print(f"asset.open.kenney skipped: {KENNEY} not found")
        return
    path = folder / "kenney.snw"
    convert_file(KENNEY, path)
    verified, unverified = open_times(path)
    asset = load_asset(path)
    record("asset.open.kenney", verified, "s", "ufbx.load_file", ufbx_parse_time(KENNEY),
           {"file_bytes": path.stat().st_size, "fbx_bytes": KENNEY.stat().st_size,
            "vertices": sum(len(m.positions) for m in asset.meshes),
            "nodes": len(asset.nodes), "keys": _keys(asset),
            "verify": True, "open_without_checksums_s": unverified, **floor_times(path)})


def bench_synthetic(folder: Path) -> None:
    asset = synthetic_asset(vertices=25_000, bones=65, keys=87_000, clips=2)
    path = folder / "synthetic.snw"
    write_asset(path, asset)
    verified, unverified = open_times(path)
    arrays = {f"{i}_{name}": value for i, item in
              enumerate([asset.nodes, *asset.meshes, *asset.skins, *asset.clips])
              for name, value in vars(item).items() if isinstance(value, np.ndarray)}
    npz = folder / "synthetic.npz"
    np.savez(npz, **arrays)

    def load_npz() -> None:
        with np.load(npz) as data:
            for name in data.files:
                data[name]

    record("asset.open.synthetic", verified, "s", "np.load(.npz) of the same arrays",
           best_time(load_npz, repeat=REPEAT),
           {"file_bytes": path.stat().st_size, "vertices": len(asset.meshes[0].positions),
            "bones": 65, "keys": _keys(asset), "verify": True,
            "open_without_checksums_s": unverified})


def main() -> None:
    with tempfile.TemporaryDirectory(prefix="bench_asset_") as folder:
        bench_kenney(Path(folder))
        bench_synthetic(Path(folder))


if __name__ == "__main__":
    main()
