"""A level with a collision mesh: picked by name at conversion (FBX, and an Asset built in
code), stored with its BVH in the .snw, loaded in place and collided with; a hostile file's
collision sections are refused naming the field."""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from course import Level
from hypothesis import given, settings
from hypothesis import strategies as st
from sinewy.collision.controller import CharacterControllers
from sinewy.collision.mesh import TriangleMesh
from sinewy.core.assets import AssetFormatError, Mesh, load_asset, write_asset
from sinewy.core.assets.collision import is_collision_name, split_collision_meshes
from sinewy.core.assets.layout import Kind
from sinewy.core.assets.synthetic import synthetic_asset
from sinewy.core.assets.validate import prepare_asset
from sinewy.core.assets.writer import encode_asset
from sinewy.core.bvh import build_bvh

sys.path.insert(0, str(Path(__file__).parents[1] / "fbx"))
sys.path.insert(0, str(Path(__file__).parents[1] / "core"))
from asset_forgery import forge, table
from fbx_ascii import write_fbx


def level_mesh(name: str) -> Mesh:
    p, t = Level().floor(10).step(0.2, 1).arrays()
    n = len(p)
    return Mesh(name, 0, p.astype(np.float32), np.tile(np.float32([0, 1, 0]), (n, 1)),
                np.zeros((n, 2), np.float32), t.reshape(-1).astype(np.uint16),
                np.array([[0, t.size, 0]], np.int32), ["stone"], None)


@pytest.mark.parametrize("name, picked", [
    ("level_collision", True), ("UCX_wall", True), ("COL_floor", True), ("level", False),
    ("collision_level", False), ("ucx_lower", False)])
def test_the_naming_convention(name, picked):
    assert is_collision_name(name) is picked


def test_an_asset_with_a_collision_mesh_round_trips_and_collides(tmp_path):
    asset = synthetic_asset(200, 5, 100)
    asset.meshes.append(level_mesh("level_collision"))
    split = split_collision_meshes(asset)
    assert [m.name for m in split.meshes] == [m.name for m in asset.meshes[:-1]]
    assert split.skins[0].mesh == 0
    write_asset(tmp_path / "level.snw", split)
    loaded = load_asset(tmp_path / "level.snw")
    (mesh,) = loaded.collision_meshes
    assert mesh.name == "level_collision" and not mesh.bvh.flags.writeable
    p, t = Level().floor(10).step(0.2, 1).arrays()
    nodes, order = build_bvh(p, t)
    assert np.array_equal(mesh.bvh, nodes)  # the converter's tree is the runtime's
    assert np.array_equal(mesh.triangles, t[order])
    level = TriangleMesh.from_collision_mesh(mesh)
    hits = level.raycast([[3, 5, 0], [0, 5, 0]], [[0, -1, 0]] * 2)
    assert hits.distance.tolist() == pytest.approx([4.8, 5.0])
    chars = CharacterControllers([(0, 0.02, 0)])
    for _ in range(40):
        chars.move(level, [(3 / 60, -0.05, 0)])
    assert chars.grounded[0] and chars.positions[0, 1] == pytest.approx(0.2, abs=0.03)


def test_opening_the_tree_costs_no_build(tmp_path):
    asset = synthetic_asset(200, 5, 100)
    asset.meshes.append(level_mesh("UCX_level"))
    write_asset(tmp_path / "level.snw", split_collision_meshes(asset))
    mesh = load_asset(tmp_path / "level.snw").collision_meshes[0]
    start = time.process_time()
    for _ in range(20):
        TriangleMesh.from_collision_mesh(mesh)
    assert (time.process_time() - start) / 20 < 0.01


def test_an_fbx_level_converts_loads_and_collides(tmp_path):
    from sinewy.fbx.convert import convert_file

    corners = [(-5, 0, -5), (5, 0, -5), (5, 0, 5), (-5, 0, 5)]
    src = write_fbx(tmp_path / "level.fbx", corners=corners, polygons=[(0, 1, 2, 3)],
                    name="UCX_floor")
    convert_file(src, tmp_path / "level.snw")
    asset = load_asset(tmp_path / "level.snw")
    assert asset.meshes == [] and [m.name for m in asset.collision_meshes] == ["UCX_floor"]
    level = TriangleMesh.from_collision_mesh(asset.collision_meshes[0])
    assert level.raycast([[1, 3, 1]], [[0, -1, 0]]).distance[0] == pytest.approx(3)
    chars = CharacterControllers([(0, 1, 0)])
    for _ in range(60):
        chars.move(level, [(0, -0.1, 0)])
    assert chars.grounded[0] and abs(chars.positions[0, 1]) < 0.03


def _forged(tmp_path, **change) -> Path:
    """A file whose collision mesh has ``change`` applied, written without the writer's
    checks (as a hostile file would be)."""
    asset = synthetic_asset(200, 5, 100)
    asset.meshes.append(level_mesh("level_collision"))
    prepared = prepare_asset(split_collision_meshes(asset))
    mesh = prepared.collision_meshes[0]
    prepared.collision_meshes[0] = replace(mesh, **{k: v(mesh) for k, v in change.items()})
    path = tmp_path / "forged.snw"
    path.write_bytes(encode_asset(prepared))
    return path


def _bvh(edit):
    def make(mesh):
        bvh = mesh.bvh.copy()
        edit(bvh)
        return bvh
    return make


def _inner(bvh):
    return np.flatnonzero(bvh["count"] == 0)


def _leaf_after_start(bvh):
    """A leaf not at triangle 0 (moving its range on by one overlaps the next leaf's)."""
    return int(np.flatnonzero((bvh["count"] > 0) & (bvh["first"] > 0))[0])


@pytest.mark.parametrize("change, message", [
    ({"node": lambda m: 99}, r"collision_meshes\[0\]\.node: 99 is out of range"),
    ({"triangles": lambda m: np.where(m.triangles == 0, 9999, m.triangles).astype(np.uint32)},
     r"collision_meshes\[0\]\.triangles: expected vertex indices"),
    ({"positions": lambda m: np.where(np.arange(len(m.positions))[:, None] == 3, np.nan,
                                      m.positions).astype(np.float32)},
     r"collision_meshes\[0\]\.positions: row 3"),
    ({"bvh": _bvh(lambda b: b["first"].__setitem__(0, 0))}, r"node 0: children at 0"),
    ({"bvh": _bvh(lambda b: b["first"].__setitem__(0, 10**6))}, r"node 0: children at"),
    ({"bvh": _bvh(lambda b: b["count"].__setitem__(np.flatnonzero(b["count"])[0], 500))},
     r"leaves to hold triangles"),
    ({"bvh": _bvh(lambda b: b["first"].__setitem__(_inner(b)[1], b["first"][_inner(b)[-1]]))},
     r"child of exactly one node"),
    ({"bvh": _bvh(lambda b: b["first"].__setitem__(_leaf_after_start(b), b["first"][
        _leaf_after_start(b)] + 1))}, r"leaves to hold triangles"),
    ({"bvh": _bvh(lambda b: b["low"].__setitem__(0, np.inf))}, r"bvh\.low: row 0"),
    ({"bvh": _bvh(lambda b: b["high"].__setitem__(5, (0, np.nan, 0)))},
     r"bvh\.high: row 5"),
    ({"bvh": _bvh(lambda b: b["low"].__setitem__(7, b["high"][7] + (0, 0, 1)))},
     r"node 7: box low .* above high"),
    ({"bvh": lambda m: m.bvh[:0]}, r"at least the root node"),
])
def test_hostile_collision_sections_are_refused_by_field(tmp_path, change, message):
    path = _forged(tmp_path, **change)
    with pytest.raises(AssetFormatError, match=message) as error:
        load_asset(path)
    assert str(path) in str(error.value)


def test_boxes_whose_size_overflows_float32_load(tmp_path):
    """Finite, ordered boxes load even where ``high - low`` is past float32's range."""
    huge = np.finfo(np.float32).max

    def widen(bvh):
        bvh["low"][0], bvh["high"][0] = -huge, huge

    assert load_asset(_forged(tmp_path, bvh=_bvh(widen))).collision_meshes[0].bvh["low"][0, 0] \
        == -huge


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_random_bytes_in_the_collision_sections_are_refused_or_safe(tmp_path_factory, data):
    """Any bytes written over the collision sections (checksums made to pass) load as a
    checked asset whose queries work, or are refused with AssetFormatError."""
    path = _level_file(tmp_path_factory.mktemp("fuzz"))
    raw = bytearray(path.read_bytes())
    rows = table(raw)
    kinds = [int(k) for k in (Kind.COLLISION_MESHES, Kind.COLLISION_POSITIONS,
                              Kind.COLLISION_TRIANGLES, Kind.BVH_NODES)]
    row = rows[rows["kind"] == data.draw(st.sampled_from(kinds))][0]
    start, size = int(row["offset"]), int(row["size"])
    at = data.draw(st.integers(start, start + size - 1))
    junk = data.draw(st.binary(min_size=1, max_size=16))
    raw[at:at + len(junk)] = junk
    path.write_bytes(forge(raw))
    try:
        asset = load_asset(path)
    except AssetFormatError as error:
        assert str(path) in str(error)
        return
    for mesh in asset.collision_meshes:
        level = TriangleMesh.from_collision_mesh(mesh)
        level.raycast([[0, 5, 0]], [[0, -1, 0]])
        level.capsule_cast([[0, 3, 0]], [[0, 4, 0]], 0.4, [[0, -5, 0]])


def _level_file(folder: Path) -> Path:
    asset = synthetic_asset(50, 2, 20, clips=1)
    asset.meshes.append(level_mesh("level_collision"))
    path = folder / "level.snw"
    write_asset(path, split_collision_meshes(asset))
    return path
