"""sinewy-gltf installed alone with core and the offline pipeline (sinewy-offline, no
sinewy-fbx), into a fresh virtual environment: found through its entry points, it converts a
glTF file built here, by its own API and by ``sinewy convert``, and the results load, with no
runtime plugin and no FBX front-end installed."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

from fresh_venv import fresh_venv

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = '''
import importlib.util, json, sys
sys.path.insert(0, sys.argv[1])
from gltf_build import Builder, triangle_scene
from pathlib import Path
from sinewy.core.assets import load_asset
from sinewy.core.cli import main
from sinewy.core.discovery import discover
from sinewy.gltf import convert_file

b = Builder()
triangle_scene(b, indices=[0, 1, 2, 0, 2, 3])
convert_file(b.glb(Path("q.glb")), "q.snw")
status = main(["convert", "q.glb", "-o", "c.snw"])
print(json.dumps({
    "plugins": sorted(info.name for info in discover()),
    "triangles": [load_asset(n).meshes[0].triangle_count for n in ("q.snw", "c.snw")],
    "convert": status,
    "absent": [n for n in ("render", "anim", "fbx") if not importlib.util.find_spec("sinewy." + n)],
}))
'''


def test_the_distribution_alone_installs_and_converts(tmp_path: Path) -> None:
    python = fresh_venv(tmp_path / "venv", "core", "offline", "gltf")
    ran = subprocess.run([str(python), "-c", SCRIPT, str(Path(__file__).parent)],
                         capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert ran.returncode == 0, ran.stderr
    assert json.loads(ran.stdout) == {"plugins": ["core", "gltf", "offline"],
                                      "triangles": [2, 2], "convert": 0,
                                      "absent": ["render", "anim", "fbx"]}
