"""KHR_draco_mesh_compression through DracoPy (the ``draco`` extra): a primitive encoded with
DracoPy here converts to the same mesh as its plain form; corrupt Draco data and a missing
decoder are one line each."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from gltf_build import Builder
from sinewy.core.assets import load_asset
from sinewy.gltf import GltfError, convert_file

DracoPy = pytest.importorskip("DracoPy")

POSITIONS = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.5, 1]], np.float32)
FACES = np.array([[0, 1, 2], [0, 2, 3], [0, 1, 4]], np.uint32)


def _draco_file(path: Path, payload: bytes | None = None) -> Path:
    encoded = DracoPy.encode(POSITIONS, FACES, quantization_bits=16, preserve_order=True)
    decoded = DracoPy.decode(encoded)
    ids = {a["attribute_type"]: a["unique_id"] for a in decoded.attributes}
    b = Builder()
    view = b.view(encoded if payload is None else payload)
    position = b.add("accessors", {"componentType": 5126, "count": len(POSITIONS),
                                   "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 1]})
    indices = b.add("accessors", {"componentType": 5125, "count": FACES.size,
                                  "type": "SCALAR"})
    extension = {"bufferView": view, "attributes": {"POSITION": ids[0]}}
    b.add("meshes", {"primitives": [{"attributes": {"POSITION": position},
                                     "indices": indices,
                                     "extensions": {"KHR_draco_mesh_compression": extension}}]})
    b.add("nodes", {"mesh": 0})
    b.json["scenes"], b.json["scene"] = [{"nodes": [0]}], 0
    b.json["extensionsUsed"] = b.json["extensionsRequired"] = ["KHR_draco_mesh_compression"]
    return b.glb(path)


def test_draco_primitive_decodes(tmp_path: Path) -> None:
    out = tmp_path / "d.snw"
    convert_file(_draco_file(tmp_path / "d.glb"), out, corner_map=True)
    mesh = load_asset(out).meshes[0]
    corners = np.asarray(mesh.positions)[np.asarray(mesh.corner_vertices)]
    # 16-bit quantisation over a unit box: within 1/65535 of the plain positions.
    np.testing.assert_allclose(corners, POSITIONS[FACES.reshape(-1)], atol=2e-5)
    assert mesh.triangle_count == 3


def test_corrupt_draco_is_one_line(tmp_path: Path) -> None:
    source = _draco_file(tmp_path / "bad.glb", payload=b"DRACO" + bytes(40))
    with pytest.raises(GltfError, match=r"bad\.glb: meshes\[0\]\.primitives\[0\]\.extensions"):
        convert_file(source, tmp_path / "bad.snw")
    assert not (tmp_path / "bad.snw").exists()


def test_without_dracopy_the_extra_is_named(tmp_path: Path,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    import sys

    source = _draco_file(tmp_path / "d.glb")
    monkeypatch.setitem(sys.modules, "DracoPy", None)  # as if not installed
    with pytest.raises(GltfError, match=r"KHR_draco_mesh_compression .*sinewy-gltf\[draco\]"):
        convert_file(source, tmp_path / "d.snw")
