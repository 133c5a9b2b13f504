"""The glTF front-end on the shared three.js Soldier.glb (tests and benchmarks only), every
row in CPU time (``time.process_time``) with its baseline in the same process:

- ``gltf.convert.soldier``: the whole in-process conversion (read, 4-influence cut, key
  reduction at the default 0.1 mm, bound atomic write); params hold the lossless conversion's
  time too. Baseline: pygltflib loading the file plus numpy decoding of every accessor (the
  least a converter over pygltflib would do).
- ``asset.open.soldier``: ``load_asset`` of the converted file (one read, checked views, every
  crc32) against the same parse-and-decode baseline.
- ``anim.size_ratio.soldier``: the clips' stored bytes against the GLB's own animation bytes
  (every sampler's float key times and values), within the 0.1 mm bound.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
from _common import SHARED, best_time, record
from sinewy.core.assets import load_asset

SOLDIER = SHARED / "assets" / "gltf" / "threejs" / "Soldier.glb"
COMPONENTS = {5120: "i1", 5121: "u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}


def pygltflib_decode(path: Path) -> list[np.ndarray]:
    """The baseline: pygltflib's GLB load, then every accessor as a numpy array."""
    import pygltflib

    gltf = pygltflib.GLTF2().load_binary(str(path))
    blob = gltf.binary_blob()
    arrays = []
    for accessor in gltf.accessors:
        view = gltf.bufferViews[accessor.bufferView]
        dtype = np.dtype(COMPONENTS[accessor.componentType])
        width = WIDTHS[accessor.type]
        start = (view.byteOffset or 0) + (accessor.byteOffset or 0)
        stride = view.byteStride or width * dtype.itemsize
        rows = np.ndarray((accessor.count, width), dtype, blob, start,
                          (stride, dtype.itemsize))
        arrays.append(rows.astype(dtype.newbyteorder("=")))
    return arrays


def animation_bytes(path: Path) -> int:
    """Bytes of the GLB's animation accessors (sampler inputs and outputs, each once)."""
    import pygltflib

    gltf = pygltflib.GLTF2().load_binary(str(path))
    used = {i for a in gltf.animations for s in a.samplers for i in (s.input, s.output)}
    return sum(gltf.accessors[i].count * WIDTHS[gltf.accessors[i].type] *
               np.dtype(COMPONENTS[gltf.accessors[i].componentType]).itemsize for i in used)


def main() -> None:
    if not SOLDIER.is_file():
        print(f"gltf rows skipped: {SOLDIER} not found")
        return
    from sinewy.gltf import convert_file

    baseline = best_time(lambda: pygltflib_decode(SOLDIER), repeat=5)
    with tempfile.TemporaryDirectory() as folder:
        out, lossless = Path(folder) / "soldier.snw", Path(folder) / "lossless.snw"
        reports = []
        convert = best_time(lambda: reports.append(convert_file(SOLDIER, out)), repeat=3)
        exact = best_time(lambda: convert_file(SOLDIER, lossless, max_error_mm=0.0,
                                               quantise=False),
                          repeat=3)
        report = reports[-1]
        record("gltf.convert.soldier", convert, "s",
               "pygltflib load + numpy decode of every accessor", baseline,
               {"lossless_s": exact, "max_error_mm": 0.1, "cpu_time": True})
        opened = best_time(lambda: load_asset(out), repeat=50)
        record("asset.open.soldier", opened, "s",
               "pygltflib load + numpy decode of every accessor", baseline,
               {"verify": True, "bytes": out.stat().st_size, "cpu_time": True})
        stored = sum(c.stored_bytes + c.weight_values.nbytes + c.weight_key_frames.nbytes
                     for c in load_asset(out).clips)
        worst = max(c["max_error_mm"] for c in report["clips"])
        record("anim.size_ratio.soldier", stored, "bytes", "the GLB's float keys",
               animation_bytes(SOLDIER), {"max_error_mm": worst, "bound_mm": 0.1,
                                          "clips": len(report["clips"])})


if __name__ == "__main__":
    main()
