"""Large-polygon triangulation: ``fbx.triangulate.2k`` and ``fbx.convert.polygon_25k``.

``fbx.triangulate.2k``: ``sinewy.offline.geometry.triangulate`` of one spiky 2002-corner polygon
(the sweep) against the converter's ear clipper on the same polygon (what every polygon over 4
corners went through before; 25k corners took minutes there, so the comparison is at 2k).
``fbx.convert.polygon_25k``: end-to-end ``convert_file`` of an FBX holding one 25 002-corner
face (reader child, triangulation, write), against the same conversion of a 3-corner face (the
fixed cost of a conversion): the goal is under a second.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
from _common import ROOT, best_time, record
from sinewy.fbx.convert import convert_file
from sinewy.offline.geometry import _ear_clip, triangulate

sys.path.insert(0, str(ROOT / "tests" / "fbx"))
from fbx_ascii import write_fbx  # the test helper that writes FBX text


def spiky(n: int) -> np.ndarray:
    angles = np.linspace(0, 2 * np.pi, n, endpoint=False)
    radii = np.where(np.arange(n) % 2, 1.0, 0.6)
    return np.c_[np.cos(angles) * radii, np.sin(angles) * radii]


def main() -> None:
    flat = spiky(2002)
    corners = np.c_[flat, np.zeros(len(flat))]
    sweep = best_time(lambda: triangulate(corners, np.array([0]), np.array([len(flat)])),
                      repeat=5)
    ear = best_time(lambda: _ear_clip(flat), repeat=1)
    record("fbx.triangulate.2k", sweep, "s", "ear clipping (the small-polygon method)", ear,
           {"corners": len(flat), "shape": "spiky star"})
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        big = spiky(25_002)
        src = write_fbx(folder / "outline.fbx", corners=[(x, 0.0, -y) for x, y in big],
                        polygons=[list(range(len(big)))])
        small = write_fbx(folder / "triangle.fbx", corners=[(0, 0, 0), (1, 0, 0), (0, 0, -1)],
                          polygons=[[0, 1, 2]])
        convert = best_time(lambda: convert_file(src, folder / "outline.snw"), repeat=3)
        fixed = best_time(lambda: convert_file(small, folder / "triangle.snw"), repeat=3)
    record("fbx.convert.polygon_25k", convert, "s", "convert_file of a 3-corner face", fixed,
           {"corners": len(big), "goal_s": 1.0, "machine": "2 shared cores, best of 3"})


if __name__ == "__main__":
    main()
