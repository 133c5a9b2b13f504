"""Tangents: generated in MikkTSpace's convention where a normal map needs them (checked on
surfaces whose tangent frame is known in closed form), taken from the file otherwise, and
stored in format 4's mesh_tangents section."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from gltf_build import Builder
from sinewy.core.assets import load_asset
from sinewy.gltf import convert_file
from sinewy.gltf.tangents import generate_tangents


def _grid(n: int) -> np.ndarray:
    """Triangles of an n x n vertex grid."""
    quads = [(r * n + c, r * n + c + 1, (r + 1) * n + c + 1, (r + 1) * n + c)
             for r in range(n - 1) for c in range(n - 1)]
    return np.array([(a, b, c, a, c, d) for a, b, c, d in quads]).reshape(-1)


@pytest.mark.parametrize(("flip_u", "expected_w"), [(False, 1.0), (True, -1.0)])
def test_plane(flip_u: bool, expected_w: float) -> None:
    x, y = np.meshgrid(np.linspace(0, 1, 4), np.linspace(0, 1, 4))
    positions = np.column_stack([x.ravel(), y.ravel(), np.zeros(16)])
    normals = np.tile([0.0, 0.0, 1.0], (16, 1))
    uvs = np.column_stack([-x.ravel() if flip_u else x.ravel(), y.ravel()])
    tangents = generate_tangents(positions, normals, uvs, _grid(4))
    # u grows along +x (or -x when mirrored); the bitangent w * cross(n, t) is +y (v up).
    np.testing.assert_allclose(tangents[:, :3], np.tile([-1.0 if flip_u else 1.0, 0, 0],
                                                        (16, 1)), atol=1e-6)
    np.testing.assert_array_equal(tangents[:, 3], expected_w)
    bitangent = tangents[:, 3:] * np.cross(normals, tangents[:, :3])
    np.testing.assert_allclose(bitangent, np.tile([0.0, 1.0, 0.0], (16, 1)), atol=1e-6)


def test_cylinder_tangents_follow_the_circumference() -> None:
    around, up = 24, 5
    angle = np.linspace(0, np.pi, around)  # half a cylinder: no seam
    a, h = np.meshgrid(angle, np.linspace(0, 1, up))
    positions = np.column_stack([np.cos(a.ravel()), h.ravel(), np.sin(a.ravel())])
    normals = np.column_stack([np.cos(a.ravel()), np.zeros(a.size), np.sin(a.ravel())])
    uvs = np.column_stack([a.ravel() / np.pi, h.ravel()])
    indices = np.array([(r * around + c, (r + 1) * around + c, (r + 1) * around + c + 1,
                         r * around + c, (r + 1) * around + c + 1, r * around + c + 1)
                        for r in range(up - 1) for c in range(around - 1)]).reshape(-1)
    tangents = generate_tangents(positions, normals, uvs, indices)
    # d(position)/d(angle), the direction of increasing u.
    expected = np.column_stack([-np.sin(a.ravel()), np.zeros(a.size), np.cos(a.ravel())])
    np.testing.assert_allclose(tangents[:, :3], expected, atol=2e-3)
    assert np.abs(np.einsum("ij,ij->i", tangents[:, :3], normals)).max() < 1e-6


def _file(tmp_path: Path, tangent: bool) -> Path:
    import io

    from PIL import Image

    b = Builder()
    positions = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    attributes = {"POSITION": b.accessor(positions, minmax=True),
                  "NORMAL": b.accessor(np.tile([0, 0, 1], (4, 1)).astype(np.float32)),
                  # glTF's v runs down: the engine's v = 1 - this = y
                  "TEXCOORD_0": b.accessor(np.column_stack([positions[:, 0],
                                                            1 - positions[:, 1]]))}
    if tangent:
        attributes["TANGENT"] = b.accessor(np.tile([0, 1, 0, -1], (4, 1)).astype(np.float32))
    picture = io.BytesIO()
    Image.new("RGB", (2, 2), (128, 128, 255)).save(picture, format="PNG")
    b.json["images"] = [{"bufferView": b.view(picture.getvalue()), "mimeType": "image/png"}]
    b.json["textures"] = [{"source": 0}]
    b.json["materials"] = [{"normalTexture": {"index": 0}}]
    b.add("meshes", {"primitives": [{"attributes": attributes, "material": 0,
                                     "indices": b.accessor(np.array([0, 1, 2, 0, 2, 3],
                                                                    np.uint16))}]})
    b.add("nodes", {"mesh": 0})
    b.json["scenes"], b.json["scene"] = [{"nodes": [0]}], 0
    return b.glb(tmp_path / f"normal-{tangent}.glb")


@pytest.mark.parametrize("tangent", [False, True])
def test_stored_in_the_snw(tmp_path: Path, tangent: bool) -> None:
    out = tmp_path / "t.snw"
    convert_file(_file(tmp_path, tangent), out)
    stored = np.asarray(load_asset(out).meshes[0].tangents)
    expected = [0, 1, 0, -1] if tangent else [1, 0, 0, 1]  # the file's, or generated
    np.testing.assert_allclose(stored, np.tile(expected, (4, 1)), atol=1e-6)


def test_no_normal_map_no_tangents(tmp_path: Path) -> None:
    from gltf_build import triangle_scene

    b = Builder()
    triangle_scene(b, indices=[0, 1, 2])
    convert_file(b.glb(tmp_path / "plain.glb"), tmp_path / "plain.snw")
    assert load_asset(tmp_path / "plain.snw").meshes[0].tangents is None


def test_second_uvs_and_colours_stored(tmp_path: Path) -> None:
    b = Builder()
    positions = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0]], np.float32)
    uv1 = np.array([[0.0, 0.0], [0.5, 0.25], [1.0, 1.0]], np.float32)
    rgb = np.array([[255, 0, 0], [0, 255, 0], [0, 0, 51]], np.uint8)  # normalized
    rgba = np.array([[0.1, 0.2, 0.3, 0.4]] * 3, np.float32)
    first = {"POSITION": b.accessor(positions, minmax=True),
             "TEXCOORD_1": b.accessor(uv1), "COLOR_0": b.accessor(rgb, normalized=True)}
    second = {"POSITION": b.accessor(positions + np.float32(1), minmax=True),
              "COLOR_0": b.accessor(rgba)}
    b.add("meshes", {"primitives": [{"attributes": first}, {"attributes": second}]})
    b.add("nodes", {"mesh": 0})
    b.json["scenes"], b.json["scene"] = [{"nodes": [0]}], 0
    convert_file(b.glb(tmp_path / "attributes.glb"), tmp_path / "a.snw", corner_map=True)
    mesh = load_asset(tmp_path / "a.snw").meshes[0]
    assert mesh.vertex_count == 6  # flat normals: one vertex per corner, 3 + 3
    corners = np.asarray(mesh.corner_vertices)
    # The second UV set in the engine's space (v up: 1 - v), zeros where a primitive lacks it.
    np.testing.assert_allclose(np.asarray(mesh.uvs1)[corners[:3]],
                               np.column_stack([uv1[:, 0], 1 - uv1[:, 1]]))
    np.testing.assert_array_equal(np.asarray(mesh.uvs1)[corners[3:]], 0)
    expected = np.column_stack([rgb / 255.0, np.ones(3)])  # VEC3: alpha 1
    np.testing.assert_allclose(np.asarray(mesh.colors)[corners[:3]], expected, atol=1e-7)
    np.testing.assert_allclose(np.asarray(mesh.colors)[corners[3:]], rgba)


@pytest.mark.parametrize(("value", "expected"), [(0.0, "handedness"), (2.0, "unit xyz"),
                                                 (float("nan"), "finite")])
def test_bad_stored_tangents_are_refused(tmp_path: Path, value: float, expected: str) -> None:
    from sinewy.core.assets import AssetFormatError, read_sections
    from sinewy.core.assets.layout import Kind

    out = tmp_path / "t.snw"
    convert_file(_file(tmp_path, True), out)
    section = next(s for s in read_sections(out) if s.kind == Kind.MESH_TANGENTS)
    data = bytearray(out.read_bytes())
    at = section.offset + (12 if expected == "handedness" else 0)  # w, or x, of vertex 0
    data[at:at + 4] = np.float32(value).tobytes()
    out.write_bytes(bytes(data))
    with pytest.raises(AssetFormatError, match=expected):
        load_asset(out, verify=False)
