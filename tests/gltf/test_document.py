"""Accessors decoded by the reader against the spec's byte layout, built in the tests: strides
(interleaved views), sparse substitution (over a buffer view and over zeros), normalized
integers of every type (the spec's formulas), matrices, every container (GLB, .gltf with a
.bin, data: URIs) and every triangle primitive mode."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from gltf_build import Builder, triangle_scene
from sinewy.gltf.document import Document
from sinewy.gltf.meshes import triangles_of


def _read(builder: Builder, tmp_path: Path, kind: str = "glb") -> Document:
    if kind == "glb":
        return Document.read(builder.glb(tmp_path / "a.glb"))
    return Document.read(builder.gltf(tmp_path / "a.gltf", embed=kind == "data"))


@pytest.mark.parametrize("kind", ["glb", "bin", "data"])
def test_interleaved_strides(tmp_path: Path, kind: str) -> None:
    rng = np.random.default_rng(1)
    positions = rng.normal(size=(7, 3)).astype(np.float32)
    uvs = rng.random((7, 2)).astype(np.float32)
    b = Builder()
    # One view, 20 bytes per vertex: position at 0, uv at 12 (the spec's interleaving).
    rows = np.zeros((7, 20), np.uint8)
    rows[:, :12] = positions.view(np.uint8).reshape(7, 12)
    rows[:, 12:] = uvs.view(np.uint8).reshape(7, 8)
    view = b.view(rows.tobytes(), stride=20)
    b.json["accessors"] += [
        {"bufferView": view, "componentType": 5126, "count": 7, "type": "VEC3"},
        {"bufferView": view, "byteOffset": 12, "componentType": 5126, "count": 7,
         "type": "VEC2"}]
    padded = b.accessor(positions, stride=16)
    doc = _read(b, tmp_path, kind)
    np.testing.assert_array_equal(doc.accessor(0, "t"), positions)
    np.testing.assert_array_equal(doc.accessor(1, "t"), uvs)
    np.testing.assert_array_equal(doc.accessor(padded, "t"), positions)


@pytest.mark.parametrize("dtype", ["i1", "u1", "i2", "u2"])
def test_normalized_integers(tmp_path: Path, dtype: str) -> None:
    info = np.iinfo(dtype)
    values = np.array([[info.min, info.max], [0, 1], [-1 if info.min else 2, info.max // 2]],
                      dtype)
    b = Builder()
    index = b.accessor(values, normalized=True)
    decoded = _read(b, tmp_path).accessor(index, "t")
    # The spec: unsigned c / MAX; signed max(c / MAX, -1).
    expected = [[max(float(c) / info.max, -1.0) for c in row] for row in values.tolist()]
    assert decoded.dtype == np.float32
    np.testing.assert_allclose(decoded, expected, rtol=0, atol=1e-7)


def test_integers_stay_integers(tmp_path: Path) -> None:
    b = Builder()
    joints = np.array([[0, 1, 2, 3], [250, 9, 0, 0]], np.uint8)
    index = b.accessor(joints)
    decoded = _read(b, tmp_path).accessor(index, "t")
    assert decoded.dtype == np.uint8
    np.testing.assert_array_equal(decoded, joints)


@pytest.mark.parametrize("with_base", [True, False])
def test_sparse(tmp_path: Path, with_base: bool) -> None:
    base = np.arange(30, dtype=np.float32).reshape(10, 3)
    indices = np.array([1, 4, 9])
    values = -np.arange(9, dtype=np.float32).reshape(3, 3) - 1
    b = Builder()
    index = b.sparse(10, 3, indices, values, base if with_base else None)
    expected = base.copy() if with_base else np.zeros((10, 3), np.float32)
    for row, value in zip(indices, values, strict=True):
        expected[row] = value
    np.testing.assert_array_equal(_read(b, tmp_path).accessor(index, "t"), expected)


def test_matrices_are_column_major(tmp_path: Path) -> None:
    matrix = np.arange(16, dtype=np.float32).reshape(4, 4)  # row-major in the test
    b = Builder()
    index = b.accessor(matrix.T.reshape(1, 16).copy(), type_name="MAT4")  # stored by columns
    np.testing.assert_array_equal(_read(b, tmp_path).accessor(index, "t")[0], matrix)


def test_byte_matrices_pad_their_columns(tmp_path: Path) -> None:
    # MAT2 of bytes: each 2-byte column starts on a 4-byte boundary (the spec's alignment).
    b = Builder()
    raw = bytes([1, 2, 0, 0, 3, 4, 0, 0])
    view = b.view(raw)
    b.json["accessors"].append({"bufferView": view, "componentType": 5121, "count": 1,
                                "type": "MAT2"})
    np.testing.assert_array_equal(_read(b, tmp_path).accessor(0, "t")[0], [[1, 3], [2, 4]])


def test_primitive_modes() -> None:
    doc = Document(Path("x.glb"), {}, None)
    indices = np.arange(6)
    np.testing.assert_array_equal(triangles_of(doc, 4, indices, "p"), [[0, 1, 2], [3, 4, 5]])
    # TRIANGLE_STRIP (the spec: v_i, v_(i+1+i%2), v_(i+2-i%2)): odd ones keep the winding.
    np.testing.assert_array_equal(triangles_of(doc, 5, np.arange(5), "p"),
                                  [[0, 1, 2], [1, 3, 2], [2, 3, 4]])
    # TRIANGLE_FAN: around the first vertex.
    np.testing.assert_array_equal(triangles_of(doc, 6, np.arange(5), "p"),
                                  [[1, 2, 0], [2, 3, 0], [3, 4, 0]])


def test_flat_normals_when_missing(tmp_path: Path) -> None:
    from sinewy.gltf.extraction import read_scene

    b = Builder()
    triangle_scene(b, normals=False, indices=[0, 1, 2, 0, 2, 3])
    raw = read_scene(b.glb(tmp_path / "flat.glb"))
    mesh = raw.meshes[0]
    assert mesh.vertex_count == 6  # one vertex per corner
    np.testing.assert_allclose(mesh.normals, np.tile([0, 0, 1], (6, 1)), atol=1e-6)
    corners = np.asarray(mesh.positions)[mesh.corner_vertices]
    quad = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    np.testing.assert_array_equal(corners, quad[[0, 1, 2, 0, 2, 3]])
