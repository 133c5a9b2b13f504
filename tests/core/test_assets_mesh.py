"""Format version 3, mesh side: the 16-bit vertex layout and its stated precision (measured
from the file's bytes with separate code), the float32 API over it, the optional corner map,
materials and images, blend shapes and weight tracks, and the refusal of other versions."""

from __future__ import annotations

import io
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from asset_forgery import forge
from PIL import Image
from sinewy.core.assets import (
    Asset,
    AssetFormatError,
    ImageData,
    MaterialData,
    MorphTargets,
    load_asset,
    read_sections,
    write_asset,
)
from sinewy.core.assets.layout import MESH_RECORD, VERSION, Kind
from sinewy.core.assets.model import has_form
from sinewy.core.assets.synthetic import synthetic_asset

# The precision docs/format.md states.
NORMAL_RADIANS = 5e-5
WEIGHT_STEP = 1 / 65535


@pytest.fixture
def asset() -> Asset:
    return synthetic_asset(vertices=400, bones=12, keys=300, clips=1, seed=8)


def _payload(path: Path, kind: Kind, owner: int = 0) -> bytes:
    section = next(s for s in read_sections(path) if s.kind == kind and s.owner == owner)
    with open(path, "rb") as data:
        data.seek(section.offset)
        return data.read(section.size)


def _unit_vectors(count: int, rng: np.random.Generator) -> np.ndarray:
    """Random directions plus the axes, the octahedron's folds and near-fold directions."""
    n = rng.normal(size=(count, 3))
    special = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1],
               [1, 1, 0], [1, -1, 1e-7], [-1, 1, -1e-7], [1, 1, 1], [-1, -1, -1]]
    n = np.vstack([n, special])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


# ---------------------------------------------------------------- vertex precision


def test_normals_within_the_stated_angle(tmp_path: Path, asset: Asset) -> None:
    """Octahedral snorm16 normals, decoded here from the section's bytes by the formula of
    docs/format.md (one vertex at a time), lie within 5e-5 rad of the normals written."""
    rng = np.random.default_rng(1)
    mesh = asset.meshes[0]
    normals = _unit_vectors(len(mesh.positions) - 11, rng)
    normals = np.vstack([normals, _unit_vectors(0, rng)])[:len(mesh.positions)]
    mesh.normals = normals.astype(np.float32)
    write_asset(tmp_path / "n.snw", asset)
    codes = np.frombuffer(_payload(tmp_path / "n.snw", Kind.MESH_NORMALS), "<i2").reshape(-1, 2)
    decoded = []
    for cx, cy in codes.tolist():
        x, y = max(cx / 32767, -1.0), max(cy / 32767, -1.0)
        z = 1 - abs(x) - abs(y)
        if z < 0:
            x, y = (1 - abs(y)) * (1 if x >= 0 else -1), (1 - abs(x)) * (1 if y >= 0 else -1)
        decoded.append(np.array([x, y, z]) / np.sqrt(x * x + y * y + z * z))
    decoded = np.array(decoded)
    written = mesh.normals.astype(np.float64)
    written /= np.linalg.norm(written, axis=1, keepdims=True)
    angle = np.arctan2(np.linalg.norm(np.cross(decoded, written), axis=1),
                       np.einsum("vc,vc->v", decoded, written))
    assert angle.max() <= NORMAL_RADIANS, angle.max()
    loaded = load_asset(tmp_path / "n.snw").meshes[0].normals
    assert loaded.dtype == np.float32 and loaded.shape == (len(written), 3)
    np.testing.assert_allclose(loaded, decoded, atol=1e-6)


def test_uvs_within_half_a_step_of_their_range(tmp_path: Path, asset: Asset) -> None:
    """unorm16 UVs within the mesh's range: error <= extent / 131070 per component."""
    rng = np.random.default_rng(2)
    mesh = asset.meshes[0]
    uvs = np.c_[rng.uniform(-3.25, 7.5, len(mesh.positions)),
                rng.uniform(0.0, 1.0, len(mesh.positions))].astype(np.float32)
    mesh.uvs = uvs
    write_asset(tmp_path / "uv.snw", asset)
    record = np.frombuffer(_payload(tmp_path / "uv.snw", Kind.MESHES), MESH_RECORD)[0]
    low, extent = record["uv_range"][:2], record["uv_range"][2:]
    np.testing.assert_allclose(low, uvs.min(axis=0))
    np.testing.assert_allclose(low + extent, uvs.max(axis=0), rtol=1e-6)
    codes = np.frombuffer(_payload(tmp_path / "uv.snw", Kind.MESH_UVS), "<u2").reshape(-1, 2)
    decoded = low.astype(np.float64) + extent * codes / 65535.0
    step = extent.astype(np.float64) / 65535
    assert (np.abs(decoded - uvs) <= step / 2 + 1e-6).all()
    np.testing.assert_allclose(load_asset(tmp_path / "uv.snw").meshes[0].uvs, decoded,
                               atol=1e-6)


def test_weights_sum_to_65535_and_stay_within_a_step(tmp_path: Path, asset: Asset) -> None:
    rng = np.random.default_rng(3)
    skin = asset.skins[0]
    weights = rng.random(skin.joints.shape) ** 3
    weights[::3, 1:] = 0.0  # single-influence vertices
    weights[1::5, 3] = 0.0
    weights[2, :] = [1e-9, 1 - 2e-9, 1e-9, 0.0]
    weights /= weights.sum(axis=1, keepdims=True)
    skin.weights = weights.astype(np.float32)
    write_asset(tmp_path / "w.snw", asset)
    codes = np.frombuffer(_payload(tmp_path / "w.snw", Kind.SKIN_WEIGHTS), "<u2").reshape(-1, 4)
    assert (codes.astype(np.int64).sum(axis=1) == 65535).all()
    assert (codes[weights == 0] == 0).all()
    assert np.abs(codes / 65535.0 - weights).max() < WEIGHT_STEP
    loaded = load_asset(tmp_path / "w.snw").skins[0]
    np.testing.assert_array_equal(loaded.weights_unorm16, codes)
    np.testing.assert_allclose(loaded.weights.sum(axis=1, dtype=np.float64), 1.0, atol=1e-6)


def test_float_forms_are_decoded_once_on_first_use(tmp_path: Path, asset: Asset) -> None:
    write_asset(tmp_path / "a.snw", asset)
    loaded = load_asset(tmp_path / "a.snw")
    mesh, skin = loaded.meshes[0], loaded.skins[0]
    assert not has_form(mesh, "normals") and not has_form(skin, "weights")
    for raw in (mesh.normals_oct16, mesh.uvs_unorm16, skin.weights_unorm16):
        assert not raw.flags.writeable and raw.base is not None  # views into the map
    assert (mesh.normals_oct16.dtype, mesh.uvs_unorm16.dtype, skin.weights_unorm16.dtype) == \
        (np.int16, np.uint16, np.uint16)
    assert mesh.normals is mesh.normals and skin.weights is skin.weights  # cached
    assert mesh.normals.dtype == mesh.uvs.dtype == skin.weights.dtype == np.float32
    mesh.normals = np.tile(np.float32([0, 1, 0]), (len(mesh.positions), 1))
    assert not has_form(mesh, "normals_oct16")  # a new float form drops the stored one
    assert (mesh.normals_oct16 == [0, 32767]).all()


def test_a_written_file_read_and_written_again_is_the_same(tmp_path: Path,
                                                           asset: Asset) -> None:
    write_asset(tmp_path / "a.snw", asset)
    write_asset(tmp_path / "b.snw", load_asset(tmp_path / "a.snw"))
    assert (tmp_path / "a.snw").read_bytes() == (tmp_path / "b.snw").read_bytes()


def test_stored_weights_that_do_not_sum_are_refused(tmp_path: Path, asset: Asset) -> None:
    write_asset(tmp_path / "a.snw", asset)
    section = next(s for s in read_sections(tmp_path / "a.snw") if s.kind == Kind.SKIN_WEIGHTS)
    data = bytearray((tmp_path / "a.snw").read_bytes())
    data[section.offset + 8 * 5] ^= 1  # vertex 5, first weight
    (tmp_path / "a.snw").write_bytes(forge(data))
    with pytest.raises(AssetFormatError, match=rf"section skin_weights\[0\] at offset "
                       rf"{section.offset}.*weights_unorm16: row 5 sums to \d+, expected 65535"):
        load_asset(tmp_path / "a.snw")


# ---------------------------------------------------------------- corner map


def test_the_corner_map_is_stored_only_when_given(tmp_path: Path, asset: Asset) -> None:
    write_asset(tmp_path / "with.snw", asset)
    mesh = asset.meshes[0]
    write_asset(tmp_path / "without.snw", replace(asset, meshes=[
        replace(mesh, corner_vertices=None)]))
    np.testing.assert_array_equal(load_asset(tmp_path / "with.snw").meshes[0].corner_vertices,
                                  mesh.corner_vertices)
    assert load_asset(tmp_path / "without.snw").meshes[0].corner_vertices is None
    assert len(_payload(tmp_path / "without.snw", Kind.MESH_CORNER_VERTICES)) == 0
    saved = (tmp_path / "with.snw").stat().st_size - (tmp_path / "without.snw").stat().st_size
    assert saved >= 4 * len(mesh.corner_vertices)


def test_corners_without_the_flag_are_refused(tmp_path: Path, asset: Asset) -> None:
    write_asset(tmp_path / "a.snw", asset)
    meshes = next(s for s in read_sections(tmp_path / "a.snw") if s.kind == Kind.MESHES)
    data = bytearray((tmp_path / "a.snw").read_bytes())
    flags = meshes.offset + MESH_RECORD.fields["flags"][1]
    data[flags:flags + 4] = (0).to_bytes(4, "little")
    (tmp_path / "a.snw").write_bytes(forge(data))
    with pytest.raises(AssetFormatError, match=r"mesh_corner_vertices\[0\].*1600 corners, but "
                       r"the mesh record says none are stored"):
        load_asset(tmp_path / "a.snw")
    data[flags:flags + 4] = (8).to_bytes(4, "little")
    (tmp_path / "a.snw").write_bytes(forge(data))
    with pytest.raises(AssetFormatError, match=r"meshes\[0\]\.flags: 0x8"):
        load_asset(tmp_path / "a.snw")


# ---------------------------------------------------------------- materials and images


def _png(width: int, height: int, colour: tuple[int, int, int]) -> bytes:
    out = io.BytesIO()
    Image.new("RGB", (width, height), colour).save(out, format="PNG")
    return out.getvalue()


def _textured(asset: Asset) -> Asset:
    images = [ImageData("skin.png", np.frombuffer(_png(4, 2, (200, 10, 10)), np.uint8), 4, 2),
              ImageData("cloth.png", _png(8, 8, (1, 2, 3)), 8, 8)]
    materials = [MaterialData("skin", np.float32([1, 0.5, 0.25, 1]), np.float32([0, 0, 0.1]),
                              0.0, 0.7, 0),
                 MaterialData("cloth", np.float32([0.2, 0.2, 0.2, 0.5]), np.zeros(3), 1.0, 0.3)]
    mesh = replace(asset.meshes[0], material_ids=np.array([1, 0]))
    return replace(asset, meshes=[mesh], materials=materials, images=images)


def test_materials_and_images_round_trip(tmp_path: Path, asset: Asset) -> None:
    textured = _textured(asset)
    write_asset(tmp_path / "t.snw", textured)
    loaded = load_asset(tmp_path / "t.snw")
    assert [m.name for m in loaded.materials] == ["skin", "cloth"]
    np.testing.assert_array_equal(loaded.materials[0].base_color, [1, 0.5, 0.25, 1])
    np.testing.assert_allclose(loaded.materials[0].emissive, [0, 0, 0.1])
    assert (loaded.materials[0].metallic, loaded.materials[1].metallic) == (0.0, 1.0)
    assert loaded.materials[0].roughness == pytest.approx(0.7)
    assert [m.base_color_texture for m in loaded.materials] == [0, -1]
    assert loaded.meshes[0].material_ids.tolist() == [1, 0]
    assert loaded.meshes[0].materials == ["skin", "cloth"]
    for mine, theirs in zip(loaded.images, textured.images, strict=True):
        assert (mine.name, mine.width, mine.height, mine.format) == (theirs.name, theirs.width,
                                                                     theirs.height, "png")
        assert not mine.data.flags.writeable
        assert bytes(mine.data) == bytes(theirs.data)
        with Image.open(io.BytesIO(bytes(mine.data))) as image:
            assert image.size == (mine.width, mine.height)
    assert load_asset(tmp_path / "t.snw").images[0].data.tobytes()[:4] == b"\x89PNG"


def test_untextured_meshes_name_no_material(tmp_path: Path, asset: Asset) -> None:
    write_asset(tmp_path / "a.snw", asset)
    loaded = load_asset(tmp_path / "a.snw")
    assert loaded.materials == [] and loaded.images == []
    assert loaded.meshes[0].material_ids.tolist() == [-1, -1]


@pytest.mark.parametrize(("field", "change"), [
    ("materials[1].base_color_texture", lambda a: setattr(a.materials[1], "base_color_texture",
                                                          2)),
    ("materials[0].base_color", lambda a: setattr(a.materials[0], "base_color", np.ones(3))),
    ("materials[0].emissive", lambda a: setattr(a.materials[0], "emissive",
                                                np.float32([np.nan, 0, 0]))),
    ("images[1].data", lambda a: setattr(a.images[1], "data", b"GIF89a....")),
    ("images[0]", lambda a: setattr(a.images[0], "width", 0)),
    ("meshes[0].material_ids", lambda a: setattr(a.meshes[0], "material_ids",
                                                 np.array([0, 2]))),
    ("meshes[0].material_ids", lambda a: setattr(a.meshes[0], "material_ids", np.array([0]))),
])
def test_bad_materials_are_refused_by_name(tmp_path: Path, asset: Asset, field: str,
                                           change) -> None:
    textured = _textured(asset)
    change(textured)
    with pytest.raises(AssetFormatError, match=re.escape(f"{field}:")):
        write_asset(tmp_path / "bad.snw", textured)
    assert not (tmp_path / "bad.snw").exists()


def test_an_image_past_its_data_is_refused(tmp_path: Path, asset: Asset) -> None:
    write_asset(tmp_path / "t.snw", _textured(asset))
    images = next(s for s in read_sections(tmp_path / "t.snw") if s.kind == Kind.IMAGES)
    data = bytearray((tmp_path / "t.snw").read_bytes())
    size = images.offset + 32 + 24  # image 1's size field
    data[size:size + 8] = (10**6).to_bytes(8, "little")
    (tmp_path / "t.snw").write_bytes(forge(data))
    with pytest.raises(AssetFormatError, match=r"section images at offset .*images\[1\]: bytes "
                       r"\d+\.\.\d+ lie past the \d+ bytes of image_data"):
        load_asset(tmp_path / "t.snw")


# ---------------------------------------------------------------- blend shapes


def _morph(vertices: int) -> MorphTargets:
    """Two channels: 'smile' with an in-between at 0.5 and a shape at 1; 'raise' at -1."""
    return MorphTargets(
        channel_names=["smile", "raise"],
        channel_shapes=np.array([[0, 2], [2, 1]]),
        channel_weights=np.float32([0.25, 0.0]),
        shape_names=["smile_half", "smile", "raise"],
        shape_weights=np.float32([0.5, 1.0, -1.0]),
        shape_ranges=np.array([[0, 2], [2, 3], [5, 1]]),
        vertices=np.array([1, 7, 1, 7, vertices - 1, 3]),
        position_deltas=np.arange(18, dtype=np.float32).reshape(6, 3) / 10,
        normal_deltas=np.zeros((6, 3), np.float32),
    )


def test_blend_shapes_and_weight_tracks_round_trip(tmp_path: Path, asset: Asset) -> None:
    targets = _morph(len(asset.meshes[0].positions))
    clip = replace(asset.clips[0], weight_channel=np.array([1]),
                   weight_key_offset=np.array([0, 3]), weight_key_frames=np.array([0, 4, 9]),
                   weight_values=np.float32([0, 1, -0.5]))
    morphed = replace(asset, meshes=[replace(asset.meshes[0], morph_targets=targets)],
                      clips=[clip])
    write_asset(tmp_path / "m.snw", morphed)
    loaded = load_asset(tmp_path / "m.snw")
    got = loaded.meshes[0].morph_targets
    assert got.channel_names == ["smile", "raise"] and got.shape_names == targets.shape_names
    for name in ("channel_shapes", "channel_weights", "shape_weights", "shape_ranges",
                 "vertices", "position_deltas", "normal_deltas"):
        np.testing.assert_array_equal(getattr(got, name), getattr(targets, name), err_msg=name)
    assert loaded.blend_channel_offsets() == [0, 2]
    assert loaded.clips[0].weight_channel.tolist() == [1]
    assert loaded.clips[0].weight_key_frames.tolist() == [0, 4, 9]
    assert loaded.clips[0].weight_values.tolist() == [0, 1, -0.5]
    assert load_asset_without(tmp_path, asset).meshes[0].morph_targets is None


def load_asset_without(tmp_path: Path, asset: Asset) -> Asset:
    write_asset(tmp_path / "plain.snw", asset)
    return load_asset(tmp_path / "plain.snw")


@pytest.mark.parametrize(("field", "change"), [
    ("morph_targets.shape_weights", lambda t: setattr(t, "shape_weights",
                                                      np.float32([1.0, 0.5, -1.0]))),
    ("morph_targets.shape_weights", lambda t: setattr(t, "shape_weights",
                                                      np.float32([0.5, 1.0, 0.0]))),
    ("morph_targets.channel_shapes", lambda t: setattr(t, "channel_shapes",
                                                       np.array([[0, 2], [1, 1]]))),
    ("morph_targets.channel_shapes", lambda t: setattr(t, "channel_shapes",
                                                       np.array([[0, 3], [3, 0]]))),
    ("morph_targets.shape_ranges", lambda t: setattr(t, "shape_ranges",
                                                     np.array([[0, 2], [2, 3], [5, 2]]))),
    ("morph_targets.vertices", lambda t: setattr(t, "vertices", np.array([1, 7, 1, 7, 400, 3]))),
    ("morph_targets.vertices", lambda t: setattr(t, "vertices", np.array([7, 1, 1, 7, 9, 3]))),
    ("morph_targets.normal_deltas", lambda t: setattr(t, "normal_deltas", np.zeros((5, 3)))),
])
def test_bad_blend_shapes_are_refused_by_name(tmp_path: Path, asset: Asset, field: str,
                                              change) -> None:
    targets = _morph(len(asset.meshes[0].positions))
    change(targets)
    bad = replace(asset, meshes=[replace(asset.meshes[0], morph_targets=targets)])
    with pytest.raises(AssetFormatError, match=rf"meshes\[0\]\.{field}:"):
        write_asset(tmp_path / "bad.snw", bad)


@pytest.mark.parametrize(("field", "tracks"), [
    ("weight_channel", dict(weight_channel=np.array([2]))),
    ("weight_channel", dict(weight_channel=np.array([0, 0]), weight_key_offset=np.array([0, 1, 2]),
                            weight_key_frames=np.array([0, 0]), weight_values=np.zeros(2))),
    ("weight_key_frames", dict(weight_key_frames=np.array([0, 4, 4]))),
    ("weight_key_offset", dict(weight_key_offset=np.array([0, 2]))),
    ("weight_values", dict(weight_values=np.float32([0, np.inf, 1]))),
])
def test_bad_weight_tracks_are_refused_by_name(tmp_path: Path, asset: Asset, field: str,
                                               tracks: dict) -> None:
    base = dict(weight_channel=np.array([1]), weight_key_offset=np.array([0, 3]),
                weight_key_frames=np.array([0, 4, 9]), weight_values=np.float32([0, 1, 2]))
    clip = replace(asset.clips[0], **(base | tracks))
    bad = replace(asset, meshes=[replace(asset.meshes[0], morph_targets=_morph(400))],
                  clips=[clip])
    with pytest.raises(AssetFormatError, match=rf"clips\[0\]\.{field}:"):
        write_asset(tmp_path / "bad.snw", bad)


# ---------------------------------------------------------------- other versions


def _as_version(path: Path, version: int, *, metadata: bytes | None = None) -> None:
    """The (current version) file as one of another version would start: its version differs;
    ``metadata`` replaces the metadata payload's bytes."""
    section = next(s for s in read_sections(path) if s.kind == Kind.METADATA)
    data = bytearray(path.read_bytes())
    data[8:12] = version.to_bytes(4, "little")
    if metadata is not None:
        data[section.offset:section.offset + section.size] = metadata.ljust(section.size)[
            :section.size]
    path.write_bytes(forge(data))


def test_another_version_is_refused_with_the_command_that_converts_again(tmp_path: Path,
                                                                         asset: Asset) -> None:
    path = tmp_path / "old hero.snw"
    write_asset(path, asset)
    _as_version(path, 2)
    with pytest.raises(AssetFormatError) as error:
        load_asset(path)
    message = str(error.value)
    assert "format version 2" in message and f"reads version {VERSION}" in message
    assert f"`sinewy convert synthetic.fbx -o '{path}'`" in message
    write_asset(path, asset)
    _as_version(path, 2, metadata=b"\xff not json")
    with pytest.raises(AssetFormatError, match=r"`sinewy convert SOURCE -o '.*old hero"
                       r"\.snw'`"):
        load_asset(path)
