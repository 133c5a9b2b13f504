"""Mutated glTF files (the built scenes and the shared three.js GLBs, as GLB and as JSON text)
and crafted JSON edits: every case is a clean conversion or one ``GltfError`` line naming the
file, with nothing written on failure. A bounded part runs in every test run, the whole under
``SINEWY_LONG=1`` (tests/campaign.py)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from campaign import cases
from campaign import seed as campaign_seed
from gltf_build import Builder, triangle_scene
from sinewy.core.assets import load_asset
from sinewy.gltf import GltfError, convert_file

ODD = [None, -1, 0, 1, 2**31, 1e308, float("nan"), "x", [], {}, True, [0] * 17, "../x.bin"]


def _scene() -> Builder:
    """A small file with every part the reader has: a skinned, morphed, textured quad on a
    two-joint skeleton, LINEAR, STEP and CUBICSPLINE samplers, a sparse accessor."""
    import io

    from PIL import Image

    b = Builder()
    node = triangle_scene(b, indices=[0, 1, 2, 0, 2, 3])
    primitive = b.json["meshes"][0]["primitives"][0]
    primitive["attributes"]["TEXCOORD_0"] = b.accessor(np.array([[0, 0], [1, 0], [1, 1], [0, 1]],
                                                                np.float32))
    primitive["attributes"]["JOINTS_0"] = b.accessor(np.array([[0, 1, 0, 0]] * 4, np.uint8))
    primitive["attributes"]["WEIGHTS_0"] = b.accessor(
        np.array([[200, 55, 0, 0]] * 4, np.uint8), normalized=True)
    primitive["targets"] = [{"POSITION": b.sparse(4, 3, np.array([1, 3]),
                                                  np.array([[0, 0, 1], [0, 0, -1]]))}]
    picture = io.BytesIO()
    Image.new("RGB", (2, 2), (9, 9, 9)).save(picture, format="PNG")
    b.json["images"] = [{"bufferView": b.view(picture.getvalue()), "mimeType": "image/png"}]
    b.json["textures"] = [{"source": 0}]
    b.json["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}},
                            "normalTexture": {"index": 0}, "alphaMode": "MASK"}]
    primitive["material"] = 0
    hip = b.add("nodes", {"name": "hip", "translation": [0, 1, 0]})
    knee = b.add("nodes", {"name": "knee", "rotation": [0, 0, 0.3827, 0.9239]})
    b.json["nodes"][hip]["children"] = [knee]
    b.json["scenes"][0]["nodes"].append(hip)
    binds = np.tile(np.eye(4, dtype=np.float32).reshape(1, 16), (2, 1))
    b.add("skins", {"joints": [hip, knee], "inverseBindMatrices": b.accessor(
        binds, type_name="MAT4")})
    b.json["nodes"][node]["skin"] = 0
    times = b.accessor(np.array([0.0, 0.5, 1.0], np.float32), minmax=True)
    values = b.accessor(np.array([[0, 0, 0, 1], [0, 0.7071, 0, 0.7071], [0, 1, 0, 0]],
                                 np.float32))
    cubic = b.accessor(np.zeros((9, 3), np.float32))
    step = b.accessor(np.array([[0.0], [1.0], [0.5]], np.float32))
    b.add("animations", {"name": "spin", "samplers": [
        {"input": times, "output": values},
        {"input": times, "output": cubic, "interpolation": "CUBICSPLINE"},
        {"input": times, "output": step, "interpolation": "STEP"}],
        "channels": [{"sampler": 0, "target": {"node": knee, "path": "rotation"}},
                     {"sampler": 1, "target": {"node": hip, "path": "translation"}},
                     {"sampler": 2, "target": {"node": node, "path": "weights"}}]})
    return b


def _mutate(data: bytes, rng: np.random.Generator) -> bytes:
    out = bytearray(data)
    kind = int(rng.integers(0, 4))
    if kind == 0:
        return bytes(out[:int(rng.integers(0, len(out)))])
    if kind == 1:
        for _ in range(int(rng.integers(1, 16))):
            out[int(rng.integers(0, len(out)))] ^= 1 << int(rng.integers(0, 8))
    elif kind == 2:
        at, count = int(rng.integers(0, len(out))), int(rng.integers(1, 64))
        out[at:at + count] = rng.bytes(count)
    else:
        at, source = int(rng.integers(0, len(out))), int(rng.integers(0, len(out)))
        out[at:at] = out[source:source + int(rng.integers(1, 256))]
    return bytes(out)


def _edit_json(gltf: dict, rng: np.random.Generator) -> dict:
    """One crafted edit: a value somewhere in the JSON replaced by an odd one."""
    paths = []

    def walk(value: object, path: tuple) -> None:
        paths.append(path)
        if isinstance(value, dict):
            for key, item in value.items():
                walk(item, (*path, key))
        elif isinstance(value, list) and len(value) < 64:
            for index, item in enumerate(value):
                walk(item, (*path, index))

    walk(gltf, ())
    path = paths[int(rng.integers(1, len(paths)))]
    where = gltf
    for key in path[:-1]:
        where = where[key]
    where[path[-1]] = ODD[int(rng.integers(0, len(ODD)))]
    return gltf


def _check(source: Path, out: Path) -> None:
    try:
        convert_file(source, out)
    except GltfError as error:
        message = str(error)
        assert "\n" not in message and str(source) in message, message
        assert not out.exists()
    else:
        load_asset(out)
        out.unlink()


def _campaign(tmp_path: Path, count: int, offset: int) -> None:
    rng = np.random.default_rng(campaign_seed(offset))
    built = _scene()
    glb = built.glb(tmp_path / "base.glb").read_bytes()
    gltf = json.loads(built.gltf(tmp_path / "base.gltf", embed=True).read_text())
    for case in range(count):
        source = tmp_path / f"case{case}.glb"
        if case % 2:
            source.write_bytes(_mutate(glb, rng))
        else:
            source = source.with_suffix(".gltf")
            source.write_text(json.dumps(_edit_json(json.loads(json.dumps(gltf)), rng)))
        _check(source, tmp_path / "out.snw")
        source.unlink()


def test_the_base_scene_converts(tmp_path: Path) -> None:
    out = tmp_path / "base.snw"
    convert_file(_scene().glb(tmp_path / "base.glb"), out)
    asset = load_asset(out)
    assert len(asset.skins) == 1 and asset.meshes[0].morph_targets is not None
    assert len(asset.images) == 1 and asset.meshes[0].tangents is not None


def test_mutated_and_crafted_files_fail_cleanly(tmp_path: Path) -> None:
    _campaign(tmp_path, cases(4000, 300), 23)


@pytest.mark.slow
def test_mutated_shared_files_fail_cleanly(threejs_dir: Path, tmp_path: Path) -> None:
    rng = np.random.default_rng(campaign_seed(24))
    data = (threejs_dir / "RobotExpressive.glb").read_bytes()
    for case in range(cases(200, 10)):
        source = tmp_path / f"robot{case}.glb"
        source.write_bytes(_mutate(data, rng))
        _check(source, tmp_path / "out.snw")
