"""Every three.js reference pose of the shared glTF files (shared/assets/gltf/README.md):
converted, loaded back, sampled and skinned through the runtime on the CPU (numpy) and GPU
(compute shaders) paths, each primitive's triangle corners within 1e-4 of the model's
bounding-box diagonal of three.js 0.187's ``getVertexPosition`` in world space."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from reference_frames import read_obj
from sinewy.anim.cli import find_clip, pose_asset

THREEJS = Path(__file__).resolve().parents[2].parent / "shared" / "assets" / "gltf" / "threejs"
REFS = sorted((THREEJS / "refs").glob("*.json")) if THREEJS.is_dir() else []
#: three works in float32: 1e-4 of the model's size (the README's tolerance).
TOLERANCE = 1e-4


def test_reference_poses_found(threejs_dir: Path) -> None:
    names = {p.stem.split(".")[0].split("_")[0] for p in REFS}
    assert names == {"RobotExpressive", "Soldier"}
    assert len(REFS) >= 2 * 14 + 1 + 2 * 4 + 1


@pytest.mark.parametrize("path", ["cpu", "gpu"])
@pytest.mark.parametrize("ref", REFS, ids=[p.stem for p in REFS])
def test_matches_threejs(threejs_dir: Path, converted_gltf, ref: Path, path: str) -> None:
    if path == "gpu":
        pytest.importorskip("moderngl")
    info = json.loads(ref.read_text())
    asset = converted_gltf(threejs_dir / info["file"])
    clip = None if info["clip"] is None else find_clip(asset, info["clip"], source=info["file"])
    time = 0.0 if clip is None else float(info["sampledClipTime"])
    try:
        positions = pose_asset(asset, clip, time, gpu=path == "gpu")
    except Exception as error:  # no GL 4.3 context here
        if path == "gpu" and "context" in str(error).lower():
            pytest.skip(f"no headless GL 4.3 context: {error}")
        raise
    reference = read_obj(ref.with_suffix(".obj"))
    box = info["bbox"]
    diagonal = float(np.linalg.norm(np.subtract(box["max"], box["min"])))
    rows = {node: row for row, node in enumerate(asset.metadata["gltf_nodes"])}
    worst = {}
    for entry in info["meshes"]:
        index = next(i for i, m in enumerate(asset.meshes)
                     if m.node == rows[entry["gltfNode"]])
        mesh = asset.meshes[index]
        first, count, _ = (int(v) for v in mesh.submeshes[entry["gltfPrimitive"]])
        corners = np.asarray(mesh.corner_vertices)[first:first + count]
        ours = np.asarray(positions[index], np.float64)[corners]
        theirs = reference.groups[entry["objName"]]
        assert ours.shape == theirs.shape, entry["objName"]
        worst[entry["objName"]] = float(np.linalg.norm(ours - theirs, axis=1).max())
    assert len(worst) == len(reference.groups)
    assert max(worst.values()) <= TOLERANCE * diagonal, {
        k: v / diagonal for k, v in worst.items() if v > TOLERANCE * diagonal}
