"""``sinewy convert`` picks the front-end by extension (files and folders, mixed FBX and glTF),
``sinewy gltf convert|info``, and ``sinewy view FILE.glb`` converting into the cache; bad
input is one line and a non-zero status."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
from gltf_build import Builder, triangle_scene
from sinewy.core.assets import load_asset

BIN = Path(sys.executable).parent
FBX = Path(__file__).resolve().parents[2].parent / "shared" / "assets" / "fbx" / "ufbx" / \
    "maya_cube_7100_binary.fbx"


def _run(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([str(BIN / "sinewy"), *args], capture_output=True, text=True,
                          timeout=300, env=env)


def _quad(path: Path) -> Path:
    b = Builder()
    triangle_scene(b, indices=[0, 1, 2, 0, 2, 3])
    return b.glb(path) if path.suffix == ".glb" else b.gltf(path)


def test_convert_a_mixed_folder(tmp_path: Path) -> None:
    source = tmp_path / "in"
    (source / "sub").mkdir(parents=True)
    _quad(source / "a.glb")
    _quad(source / "sub" / "b.gltf")
    if FBX.is_file():
        shutil.copy(FBX, source / "cube.fbx")
    done = _run("convert", str(source), "-o", str(tmp_path / "out"))
    assert done.returncode == 0, done.stderr
    assert load_asset(tmp_path / "out" / "a.snw").meshes[0].vertex_count == 4
    assert load_asset(tmp_path / "out" / "sub" / "b.snw").meshes[0].triangle_count == 2
    if FBX.is_file():
        assert load_asset(tmp_path / "out" / "cube.snw").metadata["source"] == "cube.fbx"
    again = _run("convert", str(source), "-o", str(tmp_path / "out"))
    assert "0 converted" in again.stderr and again.returncode == 0


def test_convert_one_file_and_refusals(tmp_path: Path) -> None:
    glb = _quad(tmp_path / "q.glb")
    done = _run("gltf", "convert", str(glb), "-o", str(tmp_path / "q.snw"))
    assert done.returncode == 0, done.stderr
    np.testing.assert_array_equal(load_asset(tmp_path / "q.snw").meshes[0].positions[1],
                                  [1, 0, 0])
    (tmp_path / "x.obj").write_text("v 0 0 0\n")
    bad = _run("convert", str(tmp_path / "x.obj"), "-o", str(tmp_path / "x.snw"))
    assert bad.returncode == 1 and bad.stderr.count("\n") == 1 and ".obj" in bad.stderr
    broken = tmp_path / "broken.glb"
    broken.write_bytes(glb.read_bytes()[:40])
    bad = _run("convert", str(broken), "-o", str(tmp_path / "b.snw"))
    assert bad.returncode == 1 and str(broken) in bad.stderr and "Traceback" not in bad.stderr
    assert not (tmp_path / "b.snw").exists()
    info = _run("gltf", "info", str(glb))
    assert info.returncode == 0 and '"triangles": 2' in info.stdout


def test_view_a_glb_headless(tmp_path: Path) -> None:
    glb = _quad(tmp_path / "v.glb")
    env = dict(os.environ, XDG_CACHE_HOME=str(tmp_path / "cache"))
    done = _run("view", str(glb), "--headless", "--frames", "2", "--size", "64x48", env=env)
    assert done.returncode == 0, done.stderr
    assert list((tmp_path / "cache" / "sinewy" / "view").glob("v-*.snw"))
    broken = tmp_path / "broken.glb"
    broken.write_bytes(b"glTF" + bytes(30))
    bad = _run("view", str(broken), "--headless", "--frames", "1", env=env)
    assert bad.returncode == 2 and str(broken) in bad.stderr and "Traceback" not in bad.stderr


def test_a_changed_bin_is_a_changed_source(tmp_path: Path) -> None:
    from sinewy.gltf import convert_file

    source = _quad(tmp_path / "q.gltf")  # with q.bin beside it
    out = tmp_path / "q.snw"
    assert convert_file(source, out, use_cache=True)["cached"] is False
    assert convert_file(source, out, use_cache=True)["cached"] is True
    data = bytearray((tmp_path / "q.bin").read_bytes())
    data[12:16] = np.float32(2.0).tobytes()  # vertex 1's x: 1 -> 2
    (tmp_path / "q.bin").write_bytes(bytes(data))
    assert convert_file(source, out, use_cache=True)["cached"] is False
    assert load_asset(out).meshes[0].positions[1][0] == 2.0


def test_scene_choice_and_cuts_on_the_command_line(tmp_path: Path) -> None:
    b = Builder()
    triangle_scene(b, indices=[0, 1, 2])  # scene 0: the quad's node
    other = b.add("nodes", {"name": "empty", "children": [0]})
    b.json["scenes"].append({"nodes": [other]})
    times = b.accessor(np.array([0.0, 1.0], np.float32))
    values = b.accessor(np.array([[0, 0, 0], [0, 2, 0]], np.float32))
    b.add("animations", {"name": "Take", "samplers": [{"input": times, "output": values}],
                         "channels": [{"sampler": 0,
                                       "target": {"node": 0, "path": "translation"}}]})
    glb = b.glb(tmp_path / "s.glb")
    done = _run("gltf", "convert", str(glb), "--max-error", "0", "--scene", "1", "-o",
                str(tmp_path / "s1.snw"))
    assert done.returncode == 0, done.stderr
    assert load_asset(tmp_path / "s1.snw").nodes.names == ["empty", "quad"]
    done = _run("convert", str(glb), "--cut", "up=Take:0-12", "--cut", "top=Take:12-24",
                "-o", str(tmp_path / "cut.snw"))
    assert done.returncode == 0, done.stderr
    clips = load_asset(tmp_path / "cut.snw").clips
    assert [c.name for c in clips] == ["up", "top"] and clips[1].start_time == 0.5
    bad = _run("convert", str(glb), "--cut", "up=Take:12", "-o", str(tmp_path / "bad.snw"))
    assert bad.returncode == 1 and "NAME=CLIP:FIRST-LAST" in bad.stderr
