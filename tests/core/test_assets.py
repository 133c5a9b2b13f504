"""The .snw asset format: round trip, determinism, atomic writes, views into the map, and clear
errors for bad input (writer) and bad files (reader)."""

from __future__ import annotations

import argparse
import json
import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from asset_forgery import file_offsets, forge
from sinewy.core.assets import (
    ROTATION,
    Asset,
    AssetFormatError,
    Clip,
    Mesh,
    Nodes,
    load_asset,
    read_sections,
    write_asset,
)
from sinewy.core.assets.cli import add_asset_command
from sinewy.core.assets.layout import HEADER, LAYOUT_HASH, SECTION, TRACK_RECORD, VERSION, Kind
from sinewy.core.assets.synthetic import synthetic_asset


@pytest.fixture(scope="module")
def asset() -> Asset:
    return synthetic_asset(vertices=400, bones=12, keys=900, clips=2, seed=3)


@pytest.fixture
def snw(tmp_path: Path, asset: Asset) -> Path:
    path = tmp_path / "model.snw"
    write_asset(path, asset)
    return path


def _arrays(asset: Asset) -> dict[str, np.ndarray]:
    """Every array of an asset by field path."""
    out = {f"nodes.{k}": v for k, v in vars(asset.nodes).items() if isinstance(v, np.ndarray)}
    for group in ("meshes", "skins", "clips"):
        for i, item in enumerate(getattr(asset, group)):
            out |= {f"{group}[{i}].{k}": v for k, v in vars(item).items()
                    if isinstance(v, np.ndarray)}
    return out


def _section(path: Path, kind: Kind, owner: int = 0):
    return next(s for s in read_sections(path) if s.kind == kind and s.owner == owner)


# ---------------------------------------------------------------- round trip


def test_round_trip_keeps_every_field(snw: Path, asset: Asset) -> None:
    loaded = load_asset(snw)
    assert loaded.nodes.names == asset.nodes.names
    assert loaded.meshes[0].name == asset.meshes[0].name
    assert loaded.meshes[0].materials == asset.meshes[0].materials
    assert loaded.meshes[0].node == asset.meshes[0].node
    assert loaded.skins[0].mesh == 0
    for name, array in _arrays(asset).items():
        got = _arrays(loaded)[name]
        assert got.shape == array.shape, name
        np.testing.assert_array_equal(got, array, err_msg=name)
    for mine, theirs in zip(loaded.clips, asset.clips, strict=True):
        assert (mine.name, mine.duration, mine.sample_rate, mine.source_fps, mine.start_time) == \
            (theirs.name, theirs.duration, theirs.sample_rate, theirs.source_fps,
             theirs.start_time)
    np.testing.assert_array_equal(loaded.metadata["source_to_engine"], np.eye(4))
    assert loaded.metadata["options"] == {"seed": 3}
    assert loaded.metadata["source"] == "synthetic.fbx"


def test_loaded_dtypes_are_the_contract(snw: Path) -> None:
    loaded = load_asset(snw)
    mesh, skin, clip = loaded.meshes[0], loaded.skins[0], loaded.clips[0]
    pairs = [(loaded.nodes.parents, np.int32), (loaded.nodes.levels, np.int32),
             (loaded.nodes.rotation, np.float32), (loaded.nodes.is_bone, np.bool_),
             (mesh.positions, np.float32), (mesh.indices, np.uint16),
             (mesh.submeshes, np.int32), (mesh.corner_vertices, np.uint32),
             (mesh.geometry_to_node, np.float32), (skin.joints, np.uint16),
             (skin.weights, np.float32), (skin.bones, np.int32), (skin.inverse_bind, np.float32),
             (clip.tracks, TRACK_RECORD), (clip.widths, np.uint8), (clip.bits, np.uint8)]
    for array, dtype in pairs:
        assert array.dtype == dtype
    assert mesh.geometry_to_node.shape == (4, 4)
    assert skin.inverse_bind.shape == (12, 4, 4)


def test_same_asset_gives_same_bytes(tmp_path: Path, asset: Asset) -> None:
    write_asset(tmp_path / "a.snw", asset)
    write_asset(tmp_path / "b.snw", synthetic_asset(vertices=400, bones=12, keys=900, seed=3))
    assert (tmp_path / "a.snw").read_bytes() == (tmp_path / "b.snw").read_bytes()
    other = synthetic_asset(vertices=400, bones=12, keys=900, seed=4)
    write_asset(tmp_path / "c.snw", other)
    assert (tmp_path / "a.snw").read_bytes() != (tmp_path / "c.snw").read_bytes()


def test_arrays_are_read_only_views_of_one_buffer_of_the_file(snw: Path) -> None:
    """Every array views one read-only buffer holding the file's bytes, at its section's place,
    16-aligned."""
    arrays = _arrays(load_asset(snw))
    data = snw.read_bytes()
    for (name, array), at in zip(arrays.items(), file_offsets(list(arrays.values()), data),
                                 strict=True):
        assert data[at:at + array.nbytes] == array.tobytes(), name
        assert array.__array_interface__["data"][0] % 16 == 0, name


def test_sections_are_aligned_and_cover_the_file(snw: Path) -> None:
    sections = read_sections(snw)
    assert all(s.offset % 16 == 0 for s in sections)
    assert max(s.offset + s.size for s in sections) <= snw.stat().st_size
    assert snw.stat().st_size % 16 == 0
    assert {s.kind for s in sections} >= {Kind.STRINGS, Kind.METADATA, Kind.MESH_POSITIONS}


def test_large_mesh_uses_uint32_indices(tmp_path: Path, asset: Asset) -> None:
    v = 70_000
    mesh = Mesh("big", asset.meshes[0].node, np.zeros((v, 3), np.float32),
                np.zeros((v, 3), np.float32), np.zeros((v, 2), np.float32),
                np.array([0, 1, v - 1]), np.array([[0, 3, -1]]), [], np.arange(v))
    write_asset(tmp_path / "big.snw", Asset(asset.nodes, [mesh], metadata={}))
    loaded = load_asset(tmp_path / "big.snw")
    assert loaded.meshes[0].indices.dtype == np.uint32
    assert loaded.meshes[0].indices.tolist() == [0, 1, v - 1]
    small = replace(mesh, positions=mesh.positions[:10], normals=mesh.normals[:10],
                    uvs=mesh.uvs[:10], indices=np.array([0, 1, 9], np.int64),
                    corner_vertices=np.arange(10))
    write_asset(tmp_path / "small.snw", Asset(asset.nodes, [small]))
    assert load_asset(tmp_path / "small.snw").meshes[0].indices.dtype == np.uint16


def test_eight_influence_skin_round_trips(tmp_path: Path) -> None:
    asset = synthetic_asset(vertices=100, bones=10, keys=60, influences=8, seed=5)
    write_asset(tmp_path / "wide.snw", asset)
    skin = load_asset(tmp_path / "wide.snw").skins[0]
    assert skin.influences == 8 and skin.joints.shape == (100, 8) == skin.weights.shape
    assert skin.joints.dtype == np.uint16 and skin.weights.dtype == np.float32
    np.testing.assert_array_equal(skin.joints, asset.skins[0].joints)
    np.testing.assert_allclose(skin.weights, asset.skins[0].weights, atol=1 / 65535)  # unorm16
    assert (skin.weights[::2, 4:] == 0).all() and (skin.weights[1::2, 4:] > 0).all()
    assert _section(tmp_path / "wide.snw", Kind.SKIN_JOINTS).count == 800


def test_four_influences_stay_the_default(snw: Path) -> None:
    skin = load_asset(snw).skins[0]
    assert skin.influences == 4 and skin.joints.shape == (400, 4)
    assert _section(snw, Kind.SKINS).size == 8  # mesh, influences


@pytest.mark.parametrize(("joints", "weights", "field"), [
    ((400, 6), (400, 6), "joints"), ((400,), (400,), "joints"), ((400, 8), (400, 4), "weights"),
    ((400, 4), (400, 8), "weights"),
])
def test_writer_rejects_influence_widths(tmp_path: Path, asset: Asset, joints, weights,
                                         field: str) -> None:
    def change(a: Asset) -> None:
        a.skins[0].joints = np.zeros(joints, np.uint16)
        a.skins[0].weights = np.full(weights, 1.0 / (weights[1:] or (1,))[0], np.float32)

    with pytest.raises(AssetFormatError, match=rf"skins\[0\]\.{field}: expected shape"):
        write_asset(tmp_path / "bad.snw", _broken(asset, change))


@pytest.mark.parametrize("width", [0, 5, 16, 2**32 - 1])
def test_reader_rejects_a_bad_influence_width(snw: Path, width: int) -> None:
    section = _section(snw, Kind.SKINS)
    data = bytearray(snw.read_bytes())
    data[section.offset + 4:section.offset + 8] = width.to_bytes(4, "little")
    snw.write_bytes(forge(data))
    with pytest.raises(AssetFormatError, match=rf"section skins at offset {section.offset}.*"
                       rf"influences: {width}, expected 4 or 8"):
        load_asset(snw)


def test_reader_rejects_joints_of_another_width(snw: Path) -> None:
    """A width-4 file whose record says 8: the joints no longer hold the mesh's vertices."""
    section = _section(snw, Kind.SKINS)
    data = bytearray(snw.read_bytes())
    data[section.offset + 4:section.offset + 8] = (8).to_bytes(4, "little")
    snw.write_bytes(forge(data))
    with pytest.raises(AssetFormatError, match=r"skins\[0\]\.joints: expected 400 rows"):
        load_asset(snw)


def test_empty_asset_round_trips(tmp_path: Path, asset: Asset) -> None:
    write_asset(tmp_path / "e.snw", Asset(asset.nodes))
    loaded = load_asset(tmp_path / "e.snw")
    assert (loaded.meshes, loaded.skins, loaded.clips, loaded.metadata) == ([], [], [], {})
    assert loaded.nodes.names == asset.nodes.names


# ---------------------------------------------------------------- writer validation


def _broken(asset: Asset, change) -> Asset:
    copy = Asset(replace(asset.nodes), [replace(m) for m in asset.meshes],
                 [replace(s) for s in asset.skins], [replace(c) for c in asset.clips],
                 dict(asset.metadata))
    change(copy)
    return copy


def _retrack(clip: Clip, track: int, **fields: int) -> None:
    """Change fields of one track record of ``clip`` (on a copy of its records)."""
    records = clip.tracks.copy()
    for name, value in fields.items():
        records[name][track] = value
    clip.tracks = records


@pytest.mark.parametrize(("field", "change"), [
    ("nodes.parents", lambda a: setattr(a.nodes, "parents", a.nodes.parents[::-1].copy())),
    ("nodes.rotation", lambda a: setattr(a.nodes, "rotation", a.nodes.rotation[:, :3])),
    ("nodes.levels", lambda a: setattr(a.nodes, "levels", a.nodes.levels[1:])),
    ("meshes[0].indices", lambda a: setattr(a.meshes[0], "indices",
                                            a.meshes[0].indices.astype(np.float32))),
    ("meshes[0].indices", lambda a: setattr(a.meshes[0], "indices",
                                            a.meshes[0].indices + 400)),
    ("meshes[0].positions", lambda a: setattr(a.meshes[0], "positions",
                                              np.full((400, 3), np.nan, np.float32))),
    ("meshes[0].normals", lambda a: setattr(a.meshes[0], "normals", a.meshes[0].normals[1:])),
    ("meshes[0].node", lambda a: setattr(a.meshes[0], "node", 999)),
    ("meshes[0].submeshes", lambda a: setattr(a.meshes[0], "submeshes",
                                              np.array([[0, 3, 5]]))),
    ("meshes[0].corner_vertices", lambda a: setattr(a.meshes[0], "corner_vertices",
                                                    np.array([400]))),
    ("skins[0].joints", lambda a: setattr(a.skins[0], "joints", a.skins[0].joints + 12)),
    ("skins[0].joints", lambda a: setattr(a.skins[0], "joints", a.skins[0].joints - 1.0)),
    ("skins[0].weights", lambda a: setattr(a.skins[0], "weights", a.skins[0].weights * 2)),
    ("skins[0].bones", lambda a: setattr(a.skins[0], "bones", a.skins[0].bones + 100)),
    ("skins[0].inverse_bind", lambda a: setattr(a.skins[0], "inverse_bind",
                                                a.skins[0].inverse_bind[1:])),
    ("skins[0].mesh", lambda a: setattr(a.skins[0], "mesh", 1)),
    ("clips[0].tracks", lambda a: _retrack(a.clips[0], 0, channel=3)),
    ("clips[0].tracks", lambda a: _retrack(a.clips[0], 0, node=999)),
    ("clips[0].tracks", lambda a: _retrack(a.clips[0], 1, node=a.clips[0].tracks["node"][0],
                                           channel=a.clips[0].tracks["channel"][0])),
    ("clips[0].tracks", lambda a: setattr(a.clips[0], "tracks", a.clips[0].widths)),
    ("clips[0].bits", lambda a: setattr(a.clips[0], "bits", a.clips[0].bits[:-1])),
    ("clips[1].widths", lambda a: setattr(a.clips[1], "widths", a.clips[1].widths[1:])),
    ("clips[0].frames", lambda a: setattr(a.clips[0], "frames", 0)),
    ("clips[0].sample_rate", lambda a: setattr(a.clips[0], "sample_rate", 0.0)),
    ("metadata", lambda a: a.metadata.update(bad=object())),
    # Lone surrogates (a name decoded with surrogateescape, say) have no UTF-8 bytes.
    ("nodes.names[1]", lambda a: setattr(a.nodes, "names", [a.nodes.names[0], "bone\udcff",
                                                            *a.nodes.names[2:]])),
    ("meshes[0].name", lambda a: setattr(a.meshes[0], "name", "skin\ud800")),
    ("meshes[0].materials[0]", lambda a: setattr(a.meshes[0], "materials", ["\udc80"])),
    ("clips[1].name", lambda a: setattr(a.clips[1], "name", "walk\udfff")),
    ("metadata.source_to_engine", lambda a: a.metadata.update(source_to_engine=[1, 2])),
])
def test_writer_rejects_bad_fields_by_name(tmp_path: Path, asset: Asset, field: str,
                                           change) -> None:
    path = tmp_path / "bad.snw"
    with pytest.raises(AssetFormatError) as error:
        write_asset(path, _broken(asset, change))
    assert f"{field}:" in str(error.value)
    assert str(path) in str(error.value)
    assert not path.exists()


def test_failed_write_keeps_the_old_file_and_leaves_no_temp(tmp_path: Path, asset: Asset,
                                                            monkeypatch) -> None:
    path = tmp_path / "keep.snw"
    write_asset(path, asset)
    before = path.read_bytes()
    with pytest.raises(AssetFormatError):
        write_asset(path, _broken(asset, lambda a: setattr(a.skins[0], "mesh", 5)))

    def fail(*_args):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError, match="disk full"):
        write_asset(path, synthetic_asset(vertices=100, bones=3, keys=50))
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.snw"]


# ---------------------------------------------------------------- reader errors


def test_reader_rejects_non_files_and_short_files(tmp_path: Path) -> None:
    with pytest.raises(AssetFormatError, match="cannot read"):
        load_asset(tmp_path / "missing.snw")
    (tmp_path / "empty.snw").write_bytes(b"")
    with pytest.raises(AssetFormatError, match="shorter than the 48-byte header"):
        load_asset(tmp_path / "empty.snw")
    (tmp_path / "text.snw").write_bytes(b"hello world, this is not an asset file at all!!!!")
    with pytest.raises(AssetFormatError, match=r"not a \.snw file"):
        load_asset(tmp_path / "text.snw")


def test_reader_refuses_folders_and_fifos_without_waiting(tmp_path: Path) -> None:
    with pytest.raises(AssetFormatError, match="cannot read: not a regular file"):
        load_asset(tmp_path)
    fifo = tmp_path / "pipe.snw"
    os.mkfifo(fifo)
    with pytest.raises(AssetFormatError, match="cannot read: not a regular file"):
        load_asset(fifo)  # opened without blocking on a writer that never comes


def test_version_or_layout_mismatch_names_both(snw: Path) -> None:
    data = bytearray(snw.read_bytes())
    data[8:12] = (VERSION + 1).to_bytes(4, "little")
    data[16:24] = (LAYOUT_HASH ^ 0xFF).to_bytes(8, "little")
    snw.write_bytes(forge(data))
    with pytest.raises(AssetFormatError) as error:
        load_asset(snw)
    message = str(error.value)
    assert f"version {VERSION + 1}" in message and f"version {VERSION}" in message
    assert f"{LAYOUT_HASH ^ 0xFF:#018x}" in message and f"{LAYOUT_HASH:#018x}" in message


def test_truncated_and_extended_files_are_refused(snw: Path) -> None:
    data = snw.read_bytes()
    snw.write_bytes(data[:-16])
    with pytest.raises(AssetFormatError, match="truncated or extended"):
        load_asset(snw)
    snw.write_bytes(data + b"\0" * 16)
    with pytest.raises(AssetFormatError, match="truncated or extended"):
        load_asset(snw)


def test_corrupt_payload_names_section_and_offset(snw: Path) -> None:
    section = _section(snw, Kind.MESH_POSITIONS)
    data = bytearray(snw.read_bytes())
    data[section.offset + 5] ^= 0x40
    snw.write_bytes(data)
    with pytest.raises(AssetFormatError) as error:
        load_asset(snw)
    assert f"section mesh_positions[0] at offset {section.offset}" in str(error.value)
    assert "checksum" in str(error.value)
    assert load_asset(snw, verify=False).meshes[0].positions.shape == (400, 3)


def test_out_of_range_index_is_refused_even_without_checksums(snw: Path) -> None:
    section = _section(snw, Kind.MESH_INDICES_U16)
    data = bytearray(snw.read_bytes())
    data[section.offset:section.offset + 2] = (60000).to_bytes(2, "little")
    snw.write_bytes(forge(data))
    for verify in (True, False):
        with pytest.raises(AssetFormatError) as error:
            load_asset(snw, verify=verify)
        message = str(error.value)
        assert f"section mesh_indices_u16[0] at offset {section.offset}" in message
        assert "meshes[0].indices" in message and "vertex count" in message


def test_table_in_any_order_loads_the_same(snw: Path) -> None:
    """The reader relies on no order: the table rows reversed (so also out of file order)."""
    data = bytearray(snw.read_bytes())
    count = int.from_bytes(data[12:16], "little")
    table = np.frombuffer(bytes(data[HEADER.itemsize:HEADER.itemsize + count * SECTION.itemsize]),
                          SECTION)
    data[HEADER.itemsize:HEADER.itemsize + table.nbytes] = table[::-1].tobytes()
    shuffled = snw.with_name("shuffled.snw")
    shuffled.write_bytes(forge(data))
    expected, got = _arrays(load_asset(snw)), _arrays(load_asset(shuffled))
    assert expected.keys() == got.keys()
    for name, array in expected.items():
        np.testing.assert_array_equal(got[name], array, err_msg=name)
    assert [(s.kind, s.owner) for s in read_sections(shuffled)] == \
        [(s.kind, s.owner) for s in read_sections(snw)]  # file order either way


def test_writer_orders_sections_by_owner_then_kind(snw: Path) -> None:
    sections = read_sections(snw)
    kinds = [33 if s.kind == Kind.MESH_INDICES_U32 else int(s.kind) for s in sections]
    assert [(s.owner, k) for s, k in zip(sections, kinds, strict=True)] == \
        sorted((s.owner, k) for s, k in zip(sections, kinds, strict=True))
    assert [s.offset for s in sections] == sorted(s.offset for s in sections)


def test_overlapping_sections_are_refused_in_any_order(snw: Path) -> None:
    """Two sections made to overlap (sizes kept consistent with counts), table reversed."""
    data = bytearray(snw.read_bytes())
    positions, normals = _section(snw, Kind.MESH_POSITIONS), _section(snw, Kind.MESH_NORMALS)
    count = int.from_bytes(data[12:16], "little")
    table = np.frombuffer(bytes(data[HEADER.itemsize:HEADER.itemsize + count * SECTION.itemsize]),
                          SECTION).copy()
    table["offset"][(table["kind"] == Kind.MESH_NORMALS)] = positions.offset + 16
    for rows in (table, table[::-1]):
        data[HEADER.itemsize:HEADER.itemsize + rows.nbytes] = rows.tobytes()
        snw.write_bytes(forge(data))
        with pytest.raises(AssetFormatError, match=rf"sections at offsets {positions.offset} "
                           rf"and {positions.offset + 16} overlap"):
            load_asset(snw)
    assert normals.size > 16 and positions.size > 16  # each reaches into the other


def test_clip_storage_out_of_step_with_its_records_is_refused(snw: Path) -> None:
    section = _section(snw, Kind.CLIP_WIDTHS, 1)
    data = bytearray(snw.read_bytes())
    data[section.offset + 5] = 99  # no stored number is wider than 56 bits
    snw.write_bytes(forge(data))
    with pytest.raises(AssetFormatError, match=r"section clip_widths\[1\] at offset .*"
                       r"clips\[1\]\.widths: a width of 99 bits, expected at most 56"):
        load_asset(snw)


def test_section_past_the_end_is_refused(snw: Path) -> None:
    data = bytearray(snw.read_bytes())
    row = HEADER.itemsize + 3 * SECTION.itemsize  # an entry of the table
    data[row + 8:row + 16] = (len(data) - 16).to_bytes(8, "little")  # offset
    snw.write_bytes(forge(data))
    with pytest.raises(AssetFormatError, match=r"aligned span|bytes for|overlap"):
        load_asset(snw)


# ---------------------------------------------------------------- CLI


def _cli(*args: str) -> int:
    parser = argparse.ArgumentParser(prog="sinewy")
    add_asset_command(parser.add_subparsers(dest="command", required=True))
    options = parser.parse_args(list(args))
    return options.func(options)


def test_cli_info_json_describes_the_file(snw: Path, capsys) -> None:
    assert _cli("asset", "info", str(snw), "--json") == 0
    info = json.loads(capsys.readouterr().out)
    assert info["file"] == str(snw)
    assert info["meshes"][0]["vertices"] == 400
    assert info["meshes"][0]["triangles"] == len(load_asset(snw).meshes[0].indices) // 3
    assert info["nodes"] == 14 and info["bones"] == 12
    assert info["skins"] == [{"mesh": 0, "bones": 12, "influences": 4}]
    assert [c["name"] for c in info["clips"]] == ["clip_0", "clip_1"]
    assert info["clips"][0]["sample_rate"] == 30.0 and "duration" in info["clips"][0]
    assert info["clips"][1]["keys"] > info["clips"][1]["tracks"] > 0
    assert info["clips"][1]["stored_bytes"] == load_asset(snw).clips[1].stored_bytes
    assert info["metadata"]["source"] == "synthetic.fbx"
    offsets = {s["kind"]: s["offset"] for s in info["sections"] if s["owner"] == 0}
    assert offsets["mesh_positions"] == _section(snw, Kind.MESH_POSITIONS).offset


def test_cli_info_text(snw: Path, capsys) -> None:
    assert _cli("asset", "info", str(snw)) == 0
    out = capsys.readouterr().out
    assert "body" in out and "clip_1" in out and "400 vertices" in out
    assert "12 bones, 4 influences per vertex" in out


def _reference_world(nodes) -> np.ndarray:
    """Rest world matrices the plain way: each node's T @ R @ S from its own quaternion formula,
    times its parent's, one node at a time."""
    world = np.zeros((len(nodes), 4, 4))
    for i in range(len(nodes)):
        x, y, z, w = np.asarray(nodes.rotation[i], np.float64)
        rotation = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                             [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                             [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        local = np.eye(4)
        local[:3, :3] = rotation * np.asarray(nodes.scale[i], np.float64)
        local[:3, 3] = nodes.translation[i]
        parent = int(nodes.parents[i])
        world[i] = local if parent < 0 else world[parent] @ local
    return world


def test_cli_info_gives_rest_bounds_and_skeleton_height(snw: Path, capsys) -> None:
    """Against plain numpy: the skinned rest pose's box (each vertex the weighted sum of its
    bones' world @ inverse bind) and the bones' vertical extent."""
    assert _cli("asset", "info", str(snw), "--json") == 0
    info = json.loads(capsys.readouterr().out)
    asset = load_asset(snw)
    world = _reference_world(asset.nodes)
    mesh, skin = asset.meshes[0], asset.skins[0]
    points = np.c_[np.asarray(mesh.positions, np.float64), np.ones(mesh.vertex_count)]
    skinned = np.zeros((mesh.vertex_count, 3))
    for slot in range(skin.influences):
        bones = np.asarray(skin.bones)[np.asarray(skin.joints[:, slot], int)]
        palette = world[bones] @ np.asarray(skin.inverse_bind, np.float64)[skin.joints[:, slot]]
        skinned += skin.weights[:, slot, None] * np.einsum("vab,vb->va", palette, points)[:, :3]
    np.testing.assert_allclose(info["meshes"][0]["bounds_min"], skinned.min(axis=0), atol=1e-5)
    np.testing.assert_allclose(info["meshes"][0]["size"], np.ptp(skinned, axis=0), atol=1e-5)
    np.testing.assert_allclose(info["bounds"]["max"], skinned.max(axis=0), atol=1e-5)
    heights = world[np.asarray(asset.nodes.is_bone, bool), 1, 3]
    assert info["skeleton_height"] == pytest.approx(np.ptp(heights), abs=1e-6)
    assert info["skeleton_height"] > 0 and min(info["meshes"][0]["size"]) > 0
    assert _cli("asset", "info", str(snw)) == 0
    assert f"skeleton {np.ptp(heights):.3f} m tall" in capsys.readouterr().out


def test_cli_error_is_one_line_and_non_zero(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "bad.snw"
    bad.write_bytes(b"x" * 100)
    assert _cli("asset", "info", str(bad)) != 0
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(bad) in err and "not a .snw file" in err


def test_format_doc_names_the_current_layout_hash_and_every_kind() -> None:
    doc = (Path(__file__).resolve().parents[2] / "docs" / "format.md").read_text()
    assert f"layout_hash = {LAYOUT_HASH:#018x}" in doc
    for kind in Kind:
        assert f"| {int(kind)} | `{kind.name.lower()}` |" in doc, kind.name


def test_deeply_nested_metadata_is_a_format_error(snw: Path, asset: Asset) -> None:
    write_asset(snw, Asset(asset.nodes, metadata={"pad": "x" * 5000}))
    section = _section(snw, Kind.METADATA)
    data = bytearray(snw.read_bytes())
    data[section.offset:section.offset + section.size] = b"[" * section.size
    snw.write_bytes(forge(data))
    with pytest.raises(AssetFormatError, match="section metadata at offset"):
        load_asset(snw)
    nested: list = []
    for _ in range(100_000):
        nested = [nested]
    with pytest.raises(AssetFormatError, match="metadata: expected JSON-serialisable"):
        write_asset(snw.with_name("deep.snw"), Asset(asset.nodes, metadata={"deep": nested}))


def test_converted_kenney_character_loads_and_decodes(fbx_dir: Path, tmp_path: Path,
                                                      capsys) -> None:
    convert = pytest.importorskip("sinewy.fbx.convert")
    path = tmp_path / "kenney.snw"
    convert.convert_file(fbx_dir / "ufbx" / "maya_kenney_character_7700_binary.fbx", path)
    asset = load_asset(path)
    assert len(asset.nodes) >= 58 and asset.meshes and asset.skins and asset.clips
    assert asset.meshes[0].triangle_count == 1604
    assert asset.metadata["source"] == "maya_kenney_character_7700_binary.fbx"
    assert asset.metadata["source_to_engine"].shape == (4, 4)
    clip = asset.clips[0]
    for k in range(clip.track_count):
        frames, values = clip.decode_track(k)
        assert frames[0] >= 0 and np.isfinite(values).all()
        if clip.track_channel[k] == ROTATION:
            np.testing.assert_allclose(np.linalg.norm(values, axis=1), 1.0, atol=1e-3)
    assert _cli("asset", "info", str(path), "--json") == 0
    info = json.loads(capsys.readouterr().out)
    assert info["clips"][0]["name"] == clip.name and info["clips"][0]["source_fps"] == 24.0


def test_missing_and_orphaned_sections_are_named(snw: Path) -> None:
    data = bytearray(snw.read_bytes())
    count = int.from_bytes(data[12:16], "little")
    last = HEADER.itemsize + (count - 1) * SECTION.itemsize
    kind = Kind(int.from_bytes(data[last:last + 4], "little"))
    dropped = bytearray(data)
    dropped[12:16] = (count - 1).to_bytes(4, "little")
    dropped[last:last + SECTION.itemsize] = bytes(SECTION.itemsize)
    snw.write_bytes(forge(dropped))
    with pytest.raises(AssetFormatError, match=rf"missing the {kind.name.lower()}\[1\] section"):
        load_asset(snw)
    orphan = bytearray(data)
    orphan[last + 4:last + 8] = (7).to_bytes(4, "little")  # owner 7: there are 2 clips
    snw.write_bytes(forge(orphan))
    with pytest.raises(AssetFormatError, match=r"owner 7, but the file has 2 clip records"):
        load_asset(snw)


def test_edge_sizes_round_trip(tmp_path: Path, asset: Asset) -> None:
    """No nodes at all; a clip without tracks; a mesh without triangles."""
    empty_nodes = Nodes([], np.zeros(0, np.int32), np.zeros((0, 2), np.int32),
                        np.zeros((0, 3), np.float32), np.zeros((0, 4), np.float32),
                        np.zeros((0, 3), np.float32), np.zeros(0, bool))
    write_asset(tmp_path / "none.snw", Asset(empty_nodes))
    assert len(load_asset(tmp_path / "none.snw").nodes) == 0
    still = Clip("still", 0.0, 30.0, 30.0, 0.0, 1, np.zeros(0, TRACK_RECORD),
                 np.zeros(0, np.uint8), np.zeros(0, np.uint8))
    bare = replace(asset.meshes[0], indices=np.zeros(0, np.uint16),
                   submeshes=np.zeros((0, 3), np.int32))
    write_asset(tmp_path / "edge.snw", Asset(asset.nodes, [bare], clips=[still]))
    loaded = load_asset(tmp_path / "edge.snw")
    assert loaded.clips[0].track_count == 0 and loaded.meshes[0].triangle_count == 0
    with pytest.raises(AssetFormatError, match=r"clips\[0\]\.bits: 3 bytes, the tracks need 0"):
        write_asset(tmp_path / "bad.snw", Asset(asset.nodes, clips=[
            replace(still, bits=np.zeros(3, np.uint8))]))


def test_every_single_flipped_byte_is_refused(tmp_path: Path) -> None:
    """No byte of a file goes unchecked: payloads by their crc32, the header and table by
    theirs, and the padding between sections must be zero. Every byte outside the payloads is
    flipped, and a sample of the payloads' bytes."""
    source = tmp_path / "small.snw"
    write_asset(source, synthetic_asset(vertices=12, bones=3, keys=8, clips=1, seed=9))
    data = source.read_bytes()
    payload = np.zeros(len(data), bool)
    for section in read_sections(source):
        payload[section.offset:section.offset + section.size] = True
    rng = np.random.default_rng(9)
    offsets = np.concatenate([np.flatnonzero(~payload),
                              rng.choice(np.flatnonzero(payload), 300, replace=False)])
    assert (~payload).sum() > 100  # the header, the table and real padding are covered
    flipped = tmp_path / "flipped.snw"
    for offset in offsets.tolist():
        flipped.write_bytes(data[:offset] + bytes([data[offset] ^ 0x01]) + data[offset + 1:])
        with pytest.raises(AssetFormatError):
            load_asset(flipped)
