"""The reader against crafted files that pass every checksum: string-reference bombs, non-finite
values, bad weights, a mesh with two skins, deep or non-finite metadata, sections inside the
header or the table, and files changed after they were loaded. Each is a clear
``AssetFormatError`` naming the file, the section and the field, within bounded memory."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tracemalloc
import warnings
from pathlib import Path

import numpy as np
import pytest
from asset_forgery import (
    forge,
    patch,
    replace_metadata,
    section,
    set_table,
    table,
    table_end,
    two_skin_asset,
)
from sinewy.core.assets import Asset, AssetFormatError, Skin, load_asset, write_asset
from sinewy.core.assets.cli import add_asset_command
from sinewy.core.assets.layout import MESH_RECORD, Kind
from sinewy.core.assets.synthetic import synthetic_asset
from sinewy.core.assets.validate import METADATA_DEPTH


@pytest.fixture(scope="module")
def base(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    """Two meshes with a skin each, two clips (float, quantised), room in the metadata."""
    path = tmp_path_factory.mktemp("hostile") / "base.snw"
    write_asset(path, two_skin_asset(vertices=100, bones=8, keys=300, clips=2, seed=7))
    return path.read_bytes()


def _write(tmp_path: Path, data: bytes | bytearray) -> Path:
    path = tmp_path / "crafted.snw"
    path.write_bytes(bytes(data))
    return path


def _refused(path: Path, *patterns: str, verify: bool = True) -> str:
    with pytest.raises(AssetFormatError) as error:
        load_asset(path, verify=verify)
    message = str(error.value)
    assert message.startswith(f"{path}: "), message
    for pattern in patterns:
        assert pattern in message, f"{pattern!r} not in {message!r}"
    return message


def _cli(*args: str) -> int:
    parser = argparse.ArgumentParser(prog="sinewy")
    add_asset_command(parser.add_subparsers(dest="command", required=True))
    options = parser.parse_args(list(args))
    return options.func(options)


def test_the_base_file_loads(base: bytes, tmp_path: Path) -> None:
    asset = load_asset(_write(tmp_path, base))
    assert [skin.mesh for skin in asset.skins] == [0, 1] and len(asset.clips) == 2


# ---------------------------------------------------------------- string references


def _string_bomb(tmp_path: Path, length: int, nodes: int) -> Path:
    """Every node name referencing one ``length``-byte name."""
    asset = synthetic_asset(vertices=16, bones=nodes - 2, keys=20, clips=1, seed=1)
    asset.nodes.names[5] = "x" * length
    path = tmp_path / "bomb.snw"
    write_asset(path, asset)
    data = bytearray(path.read_bytes())
    names = section(data, Kind.NODE_NAMES)
    start = int(names["offset"])
    refs = np.frombuffer(bytes(data[start:start + int(names["size"])]), "<u4").reshape(-1, 2)
    bomb = np.tile(refs[5], (len(refs), 1))
    return _write(tmp_path, patch(data, Kind.NODE_NAMES, 0, 0, bomb.tobytes()))


def test_string_reference_bomb_is_refused_within_bounded_memory(tmp_path: Path,
                                                                capsys) -> None:
    """300 references to one 512 KiB name would decode 150 MiB from a 0.6 MB file."""
    path = _string_bomb(tmp_path, 2**19, 300)
    size = path.stat().st_size
    tracemalloc.start()
    try:
        message = _refused(path, "section node_names at offset", "string references",
                           "more than")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 3 * size + 2**20, f"peak {peak} bytes for a {size}-byte file"
    assert len(message) < 400
    assert _cli("asset", "info", str(path), "--json") == 1
    captured = capsys.readouterr()
    assert captured.out == "" and len(captured.err.strip().splitlines()) == 1


def test_the_converters_cache_check_refuses_a_bomb_within_bounded_memory(
        tmp_path: Path) -> None:
    """The offline pipeline reads an existing output to see whether it is up to date."""
    cache = pytest.importorskip("sinewy.offline.cache")
    path = _string_bomb(tmp_path, 2**19, 300)
    tracemalloc.start()
    try:
        assert "string" in cache.output_problem(path, "0" * 64, {}, "any version")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 3 * path.stat().st_size + 2**20


def test_repeated_names_within_the_bound_load(tmp_path: Path) -> None:
    """The bound is on the text all references decode: names shared by many nodes are fine."""
    asset = synthetic_asset(vertices=16, bones=2000, keys=20, clips=1, seed=1)
    asset.nodes.names[:] = ["mixamorig:LeftHandIndex1_end"] * len(asset.nodes.names)
    path = tmp_path / "same.snw"
    write_asset(path, asset)
    assert load_asset(path).nodes.names == asset.nodes.names


# ---------------------------------------------------------------- values


NON_FINITE = [np.nan, np.inf, -np.inf]
FLOAT_SECTIONS = [  # kind, owner, element to spoil, the field and row the error names
    (Kind.NODE_TRANSLATION, 0, 7, "nodes.translation: row 2"),
    (Kind.NODE_ROTATION, 0, 0, "nodes.rotation: row 0"),
    (Kind.NODE_SCALE, 0, 29, "nodes.scale: row 9"),
    (Kind.MESH_POSITIONS, 1, 31, "meshes[1].positions: row 10"),
    (Kind.SKIN_INVERSE_BIND, 1, 16 * 3 + 5, "skins[1].inverse_bind: row 3"),
]


@pytest.mark.parametrize("value", NON_FINITE)
@pytest.mark.parametrize(("kind", "owner", "element", "field"), FLOAT_SECTIONS)
def test_non_finite_floats_are_refused_with_or_without_checksums(
        base: bytes, tmp_path: Path, kind: Kind, owner: int, element: int, field: str,
        value: float) -> None:
    row = section(base, kind, owner)
    path = _write(tmp_path, patch(bytearray(base), kind, owner, 4 * element,
                                  np.float32(value).tobytes()))
    for verify in (True, False):
        _refused(path, f"section {kind.name.lower()}[{owner}]" if kind >= Kind.MESH_POSITIONS
                 else f"section {kind.name.lower()} ", f"at offset {int(row['offset'])}",
                 field, "finite", verify=verify)


@pytest.mark.parametrize("value", NON_FINITE)
def test_a_non_finite_geometry_to_node_is_refused(base: bytes, tmp_path: Path,
                                                  value: float) -> None:
    at = MESH_RECORD.itemsize + MESH_RECORD.fields["geometry_to_node"][1] + 4 * 6  # record 1
    path = _write(tmp_path, patch(bytearray(base), Kind.MESHES, 0, at,
                                  np.float32(value).tobytes()))
    _refused(path, "section meshes at offset", "meshes[1].geometry_to_node", "finite")


def test_the_writer_refuses_floats_past_float32_without_warning(tmp_path: Path) -> None:
    """1e39 is finite as a float64 and inf as the float32 the file stores."""
    asset = synthetic_asset(vertices=16, bones=3, keys=20, clips=1)
    asset.meshes[0].positions = asset.meshes[0].positions.astype(np.float64)
    asset.meshes[0].positions[4, 1] = 1e39
    with warnings.catch_warnings(), \
            pytest.raises(AssetFormatError, match=r"meshes\[0\]\.positions: row 4"):
        warnings.simplefilter("error")  # no overflow warning from the cast
        write_asset(tmp_path / "big.snw", asset)
    assert not (tmp_path / "big.snw").exists()


def _weights(data: bytes, owner: int) -> np.ndarray:
    row = section(data, Kind.SKIN_WEIGHTS, owner)
    start = int(row["offset"])
    return np.frombuffer(data[start:start + int(row["size"])], "<u2").reshape(-1, 4).copy()


@pytest.mark.parametrize(("row", "change", "expected"), [
    (3, lambda w: w + np.array([1, 0, 0, 0]), "row 3 sums to 65536"),
    (9, lambda w: w // 2 * [1, 0, 0, 0], "row 9 sums to"),
    (11, lambda w: w * 0, "row 11 sums to 0"),
])
def test_stored_weights_that_do_not_sum_to_one_are_refused(
        base: bytes, tmp_path: Path, row: int, change, expected: str) -> None:
    weights = _weights(base, 1).astype(np.int64)
    weights[row] = change(weights[row])
    path = _write(tmp_path, patch(bytearray(base), Kind.SKIN_WEIGHTS, 1, 0,
                                  weights.astype("<u2").tobytes()))
    _refused(path, "section skin_weights[1] at offset", f"skins[1].weights_unorm16: {expected}",
             verify=False)


@pytest.mark.parametrize(("row", "change", "expected"), [
    (3, lambda w: w + np.array([-0.25, 0.25, 0, 0]), "row 3 has a negative weight"),
    (5, lambda w: w * [1, np.nan, 1, 1], "row 5 is not finite"),
    (9, lambda w: w * 0.5, "row 9 sums to 0.5"),
    (11, lambda w: w * 0 + [1, 1, 0, 0], "row 11 sums to 2"),
])
def test_the_writer_refuses_weights_that_are_negative_nan_or_not_normalised(
        tmp_path: Path, row: int, change, expected: str) -> None:
    asset = synthetic_asset(vertices=16, bones=3, keys=20, clips=1)
    weights = asset.skins[0].weights.copy()
    weights[row] = change(weights[row])
    asset.skins[0].weights = weights
    with pytest.raises(AssetFormatError, match=rf"skins\[0\]\.weights: {expected}"):
        write_asset(tmp_path / "bad.snw", asset)
    assert not (tmp_path / "bad.snw").exists()


def _metadata(data: bytes) -> dict:
    row = section(data, Kind.METADATA)
    start = int(row["offset"])
    return json.loads(data[start:start + int(row["size"])])


@pytest.mark.parametrize(("matrix", "expected"), [
    (np.zeros((4, 4)), "not invertible"),
    (np.diag([1.0, 1.0, 0.0, 1.0]), "not invertible"),
    ([[1, 2, 3, 0], [2, 4, 6, 0], [0, 0, 1, 0], [0, 0, 0, 1]], "not invertible"),
    (np.diag([1.0, 1.0, 1.0, 1e39]), "finite"),
    ([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]], "last row"),
    ([[1, 0, 0], [0, 1, 0], [0, 0, 1]], "4x4"),
    ("eye", "4x4"),
])
def test_a_bad_source_to_engine_is_refused(base: bytes, tmp_path: Path, matrix,
                                           expected: str) -> None:
    metadata = _metadata(base) | {"pad": ""}  # room for longer numbers
    metadata["source_to_engine"] = np.asarray(matrix).tolist()
    text = json.dumps(metadata, sort_keys=True, separators=(",", ":")).encode()
    path = _write(tmp_path, replace_metadata(bytearray(base), text))
    _refused(path, "section metadata at offset", "source_to_engine", expected)


def test_the_writer_refuses_a_singular_source_to_engine(tmp_path: Path) -> None:
    asset = synthetic_asset(vertices=16, bones=3, keys=20, clips=1)
    asset.metadata["source_to_engine"] = np.zeros((4, 4), np.float32)
    with pytest.raises(AssetFormatError, match=r"metadata.source_to_engine: .*not invertible"):
        write_asset(tmp_path / "zero.snw", asset)


def test_a_mesh_with_two_skins_is_refused(base: bytes, tmp_path: Path) -> None:
    path = _write(tmp_path, patch(bytearray(base), Kind.SKINS, 0, 8, (0).to_bytes(4, "little")))
    _refused(path, "section skins at offset", "skins[1].mesh: mesh 0 already has a skin "
             "(skins[0])")
    asset = load_asset(_write(tmp_path, base))
    twice = Asset(asset.nodes, asset.meshes, [asset.skins[0], Skin(*[
        getattr(asset.skins[1], name) for name in ("mesh", "joints", "weights", "bones",
                                                   "inverse_bind")])])
    twice.skins[1].mesh = 0
    with pytest.raises(AssetFormatError, match=r"skins\[1\]\.mesh: mesh 0 already has a skin"):
        write_asset(tmp_path / "twice.snw", twice)


# ---------------------------------------------------------------- metadata


@pytest.mark.parametrize("depth", [METADATA_DEPTH, METADATA_DEPTH + 1, 600, 2000])
def test_metadata_nesting_is_bounded(base: bytes, tmp_path: Path, depth: int,
                                     capsys) -> None:
    """The object itself is level 1; ``depth - 1`` lists inside it."""
    text = b'{"a":' + b"[" * (depth - 1) + b"]" * (depth - 1) + b"}"
    path = _write(tmp_path, replace_metadata(bytearray(base), text))
    if depth <= METADATA_DEPTH:
        assert load_asset(path).metadata["a"] == json.loads(text)["a"]
        assert _cli("asset", "info", str(path), "--json") == 0
        assert json.loads(capsys.readouterr().out)["metadata"]["a"] == json.loads(text)["a"]
        return
    _refused(path, "section metadata at offset", f"nested deeper than {METADATA_DEPTH}")
    assert _cli("asset", "info", str(path), "--json") == 1
    captured = capsys.readouterr()
    assert captured.out == "" and len(captured.err.strip().splitlines()) == 1


@pytest.mark.parametrize("value", [b"NaN", b"Infinity", b"-Infinity", b"1e999", b"-2e400",
                                   b"[1, 2, NaN]", b'{"b": {"c": 1' + b"0" * 400 + b".5}}"])
def test_non_finite_metadata_numbers_are_refused(base: bytes, tmp_path: Path,
                                                 value: bytes) -> None:
    path = _write(tmp_path, replace_metadata(bytearray(base), b'{"a":' + value + b"}"))
    _refused(path, "section metadata at offset", "not a finite number")


def test_the_writer_refuses_metadata_it_could_not_read(tmp_path: Path) -> None:
    asset = synthetic_asset(vertices=16, bones=3, keys=20, clips=1)
    deep: list = []
    for _ in range(METADATA_DEPTH):
        deep = [deep]
    asset.metadata["deep"] = deep
    with pytest.raises(AssetFormatError, match=f"metadata: nested deeper than {METADATA_DEPTH}"):
        write_asset(tmp_path / "deep.snw", asset)


def _strict(text: str) -> object:
    def refuse(constant: str) -> None:
        raise ValueError(f"{constant} is not JSON")
    return json.loads(text, parse_constant=refuse)


def test_info_json_is_strict_json(base: bytes, tmp_path: Path, capsys) -> None:
    assert _cli("asset", "info", str(_write(tmp_path, base)), "--json") == 0
    info = _strict(capsys.readouterr().out)
    assert info["metadata"]["pad"] == "x" * 4096 and len(info["skins"]) == 2


# ---------------------------------------------------------------- sections and the table


@pytest.mark.parametrize(("kind", "owner"), [(Kind.BLEND_VERTICES, 0), (Kind.NODE_IS_BONE, 0),
                                             (Kind.MESH_SUBMESHES, 1), (Kind.CLIP_BITS, 0)])
def test_a_section_inside_the_header_or_the_table_is_refused(base: bytes, tmp_path: Path,
                                                             kind: Kind, owner: int) -> None:
    """Mesh 0 has no blend shapes: its blend_vertices section is empty (it starts inside the
    header and holds nothing, still refused)."""
    end = table_end(base)
    rows = table(base)
    at = np.flatnonzero((rows["kind"] == kind) & (rows["owner"] == owner))[0]
    for offset in (0, 16, 32, 48, end - 16 - int(rows["size"][at]) // 16 * 16):
        moved = rows.copy()
        moved["offset"][at] = offset
        path = _write(tmp_path, set_table(bytearray(base), moved))
        _refused(path, f"expected a 16-aligned span in {end}..{len(base)}", verify=False)


def test_huge_counts_and_offsets_are_refused_without_allocating(base: bytes,
                                                                tmp_path: Path) -> None:
    rows = table(base)
    at = np.flatnonzero(rows["kind"] == Kind.MESH_POSITIONS)[0]
    tracemalloc.start()
    try:
        for count, offset in ((2**32 - 1, rows["offset"][at]), (rows["count"][at], 2**63),
                              (2**31, 2**64 - 2**35)):
            huge = rows.copy()
            huge["count"][at], huge["offset"][at] = count, offset
            huge["size"][at] = (int(count) * 12) % 2**64
            _refused(_write(tmp_path, set_table(bytearray(base), huge)), "section table entry")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 4 * len(base) + 2**20


# ---------------------------------------------------------------- a file changed after loading


CHANGE_AFTER_LOAD = """
import os, sys
import numpy as np
from sinewy.core.assets import load_asset
path, how, other = sys.argv[1], sys.argv[2], sys.argv[3]
asset = load_asset(path)
items = [asset.nodes, *asset.meshes, *asset.skins, *asset.clips]
arrays = [v for item in items for v in vars(item).values() if isinstance(v, np.ndarray)]
before = [a.copy() for a in arrays], list(asset.nodes.names), repr(asset.metadata)
size = os.path.getsize(path)
if how == "truncate":
    os.truncate(path, 0)
elif how == "halve":
    os.truncate(path, size // 2)
elif how == "overwrite":
    with open(path, "r+b") as out:
        out.write(b"\\xff" * size)
elif how == "other":
    with open(path, "r+b") as out:
        out.write(open(other, "rb").read())
after = [a.copy() for a in arrays], list(asset.nodes.names), repr(asset.metadata)
same = all(np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
           for a, b in zip(before[0], after[0]))
print("same" if same and before[1:] == after[1:] else "changed")
"""


@pytest.mark.parametrize("how", ["truncate", "halve", "overwrite", "other"])
def test_a_file_changed_after_loading_cannot_reach_the_asset(base: bytes, tmp_path: Path,
                                                              how: str) -> None:
    path = _write(tmp_path, base)
    other = tmp_path / "other.snw"
    write_asset(other, synthetic_asset(vertices=400, bones=8, keys=300, clips=2, seed=8))
    done = subprocess.run([sys.executable, "-c", CHANGE_AFTER_LOAD, str(path), how, str(other)],
                          capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, f"exit status {done.returncode}: {done.stderr[-2000:]}"
    assert done.stdout.strip() == "same"


def test_a_file_that_shrinks_while_being_read_is_refused(base: bytes, tmp_path: Path,
                                                         monkeypatch) -> None:
    """The size the reader was told (fstat) and the bytes it got differ: a clean error."""
    path = _write(tmp_path, base)
    real_fstat = os.fstat

    def stale_fstat(fd: int) -> os.stat_result:
        fields = list(real_fstat(fd))
        fields[6] += 4096  # st_size: as it was before someone truncated the file
        return os.stat_result(fields)

    monkeypatch.setattr(os, "fstat", stale_fstat)
    _refused(path, f"read {len(base)} of {len(base) + 4096} bytes", "changed while")


def test_loaded_arrays_do_not_depend_on_the_file(base: bytes, tmp_path: Path) -> None:
    """Deleting the file right after loading: every array still reads the same bytes."""
    path = _write(tmp_path, base)
    asset = load_asset(path)
    path.unlink()
    assert forge(bytearray(base)) == bytearray(base)  # the base file's checksums are right
    names = section(base, Kind.MESH_POSITIONS, 1)
    start = int(names["offset"])
    expected = np.frombuffer(base[start:start + int(names["size"])], "<f4").reshape(-1, 3)
    np.testing.assert_array_equal(asset.meshes[1].positions, expected)
    assert not asset.meshes[1].positions.flags.writeable
