"""Mutation fuzzing of the .snw reader: every mutated file either loads into a fully consistent
asset whose arrays lie inside the map, or raises AssetFormatError; nothing else escapes (not
even a warning).

CI runs 2400 deterministic cases (and 1200 on a file with an 8-influence skin); SINEWY_LONG=1
runs a longer campaign (marked slow).
"""

from __future__ import annotations

import mmap
import os
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from asset_forgery import forge
from sinewy.core.assets import ROTATION, Asset, AssetFormatError, load_asset, write_asset
from sinewy.core.assets.layout import HEADER, SECTION
from sinewy.core.assets.synthetic import synthetic_asset

Mutation = Callable[[bytearray, np.random.Generator], bytearray]
INTERESTING = [0, 1, 2, 15, 16, 17, 48, 255, 0x7FFF, 0xFFFF, 0x10000, 0x7FFFFFFF, 0xFFFFFFFF,
               2**63 - 1, 2**64 - 1]


def _base_file(folder: Path, influences: int) -> bytes:
    """A realistic small file: skinned mesh, node tree, a float clip and a quantised clip."""
    path = folder / f"base{influences}.snw"
    write_asset(path, synthetic_asset(vertices=150, bones=8, keys=300, clips=2,
                                      influences=influences, seed=11))
    return path.read_bytes()


@pytest.fixture(scope="module")
def original(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    return _base_file(tmp_path_factory.mktemp("fuzz"), 4)


@pytest.fixture(scope="module")
def original_wide(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    """The same with an 8-influence skin."""
    return _base_file(tmp_path_factory.mktemp("fuzz"), 8)


def _table(data: bytearray) -> np.ndarray:
    header = np.frombuffer(bytes(data[:HEADER.itemsize]), HEADER)[0]
    end = HEADER.itemsize + int(header["section_count"]) * SECTION.itemsize
    return np.frombuffer(bytes(data[HEADER.itemsize:end]), SECTION)


def bit_flips(data: bytearray, rng: np.random.Generator) -> bytearray:
    for _ in range(rng.integers(1, 9)):
        i = rng.integers(len(data))
        data[i] ^= 1 << int(rng.integers(8))
    return data


def truncate(data: bytearray, rng: np.random.Generator) -> bytearray:
    return data[:rng.integers(len(data))]


def extend(data: bytearray, rng: np.random.Generator) -> bytearray:
    return data + rng.bytes(int(rng.integers(1, 64)))


def extend_forged(data: bytearray, rng: np.random.Generator) -> bytearray:
    """Extension with the header's file size updated: the extra bytes are unreferenced."""
    data += bytes(16 * int(rng.integers(1, 4)))
    data[24:32] = len(data).to_bytes(8, "little")
    return forge(data)


def header_field(data: bytearray, rng: np.random.Generator) -> bytearray:
    name = HEADER.names[rng.integers(1, len(HEADER.names))]
    start, size = HEADER.fields[name][1], HEADER.fields[name][0].itemsize
    _overwrite(data, start, size, rng)
    return forge(data) if rng.random() < 0.7 else data


def table_field(data: bytearray, rng: np.random.Generator) -> bytearray:
    row = int(rng.integers(len(_table(data))))
    name = SECTION.names[rng.integers(len(SECTION.names))]
    start = HEADER.itemsize + row * SECTION.itemsize + SECTION.fields[name][1]
    _overwrite(data, start, SECTION.fields[name][0].itemsize, rng)
    return forge(data) if rng.random() < 0.9 else data


def swap_entries(data: bytearray, rng: np.random.Generator) -> bytearray:
    """Two table entries exchange their offset/size/count (a consistent-looking table lie)."""
    table = _table(data).copy()
    a, b = rng.choice(len(table), 2, replace=False)
    for name in ("offset", "size", "count"):
        table[name][[a, b]] = table[name][[b, a]]
    data[HEADER.itemsize:HEADER.itemsize + table.nbytes] = table.tobytes()
    return forge(data)


def shuffle_rows(data: bytearray, rng: np.random.Generator) -> bytearray:
    """The table rows in another order, sometimes with one field changed as well: the reader
    may not rely on the writer's order."""
    table = _table(data)[rng.permutation(len(_table(data)))].copy()
    if rng.random() < 0.5:
        name = SECTION.names[rng.integers(len(SECTION.names))]
        row = rng.integers(len(table))
        table[name][row] = (int(table[name][row]) + int(rng.choice([-16, -1, 1, 16]))) % \
            (1 << (8 * table.dtype[name].itemsize))
    data[HEADER.itemsize:HEADER.itemsize + table.nbytes] = table.tobytes()
    return forge(data)


def payload_forged(data: bytearray, rng: np.random.Generator) -> bytearray:
    """Random overwrites inside one section's payload, checksums recomputed: this reaches the
    index and range checks of the loaded asset."""
    table = _table(data)
    row = table[rng.integers(len(table))]
    start, size = int(row["offset"]), int(row["size"])
    if size == 0:
        return bit_flips(data, rng)
    for _ in range(rng.integers(1, 4)):
        width = int(rng.choice([1, 2, 4]))
        at = start + int(rng.integers(max(1, size - width + 1)))
        value = int(rng.choice(INTERESTING)) if rng.random() < 0.5 else int(rng.integers(2**32))
        data[at:at + width] = (value & ((1 << (8 * width)) - 1)).to_bytes(width, "little")
    return forge(data)


def random_block(data: bytearray, rng: np.random.Generator) -> bytearray:
    at = int(rng.integers(len(data)))
    block = rng.bytes(int(rng.integers(1, 32)))
    data[at:at + len(block)] = block
    return forge(data) if rng.random() < 0.5 else data


def _overwrite(data: bytearray, start: int, size: int, rng: np.random.Generator) -> None:
    old = int.from_bytes(data[start:start + size], "little")
    choice = rng.integers(4)
    if choice == 0:
        value = int(rng.choice(INTERESTING))
    elif choice == 1:
        value = old + int(rng.choice([-17, -16, -1, 1, 16, 17, 4096]))
    elif choice == 2:
        value = int(rng.integers(len(data) + 64))
    else:
        value = int.from_bytes(rng.bytes(size), "little")
    data[start:start + size] = (value % (1 << (8 * size))).to_bytes(size, "little")


MUTATIONS: list[Mutation] = [bit_flips, truncate, extend, extend_forged, header_field,
                             table_field, table_field, swap_entries, shuffle_rows,
                             payload_forged,
                             payload_forged, payload_forged, random_block]


def check_consistent(asset: Asset, size: int) -> None:
    """What a successful load promises the runtime: every array readable and inside the map,
    every index in range."""
    nodes = asset.nodes
    n = len(nodes.names)
    arrays = [v for item in [nodes, *asset.meshes, *asset.skins, *asset.clips]
              for v in vars(item).values() if isinstance(v, np.ndarray)]
    for array in arrays:
        base = array
        while isinstance(base, np.ndarray):
            base = base.base
        assert isinstance(base, mmap.mmap) and len(base) == size
        whole = np.frombuffer(base, np.uint8)
        lo = whole.__array_interface__["data"][0]
        start = array.__array_interface__["data"][0]
        assert lo <= start and start + array.nbytes <= lo + size  # inside the map
        array.tobytes()  # readable to the last byte
    assert (nodes.parents < np.arange(n)).all() and (nodes.parents >= -1).all()
    for array in (nodes.translation, nodes.rotation, nodes.scale, nodes.is_bone):
        assert len(array) == n
    for mesh in asset.meshes:
        v = len(mesh.positions)
        assert 0 <= mesh.node < n and len(mesh.normals) == v == len(mesh.uvs)
        assert mesh.indices.size == 0 or int(mesh.indices.max()) < v
        assert mesh.corner_vertices.size == 0 or int(mesh.corner_vertices.max()) < v
        for first, count, material in mesh.submeshes.tolist():
            assert 0 <= first <= first + count <= len(mesh.indices)
            assert -1 <= material < len(mesh.materials)
    for skin in asset.skins:
        v = len(asset.meshes[skin.mesh].positions)
        assert skin.influences in (4, 8) and skin.joints.shape == (v, skin.influences)
        assert skin.weights.shape == skin.joints.shape
        assert skin.joints.size == 0 or int(skin.joints.max()) < len(skin.bones)
        assert len(skin.inverse_bind) == len(skin.bones)
        assert ((skin.bones >= 0) & (skin.bones < n)).all()
    for clip in asset.clips:
        assert ((clip.track_node >= 0) & (clip.track_node < n)).all()
        try:
            keys = clip.decode()
        except AssetFormatError as error:  # a value no track may hold: refused when decoded
            assert repr(clip.name) in str(error)
            continue
        offsets = keys.key_offset
        assert offsets[0] == 0 and offsets[-1] == len(keys.frames) == len(keys.values)
        assert (np.diff(offsets) >= 1).all()
        for k in range(clip.track_count):
            frames = keys.frames[offsets[k]:offsets[k + 1]]
            assert (np.diff(frames) > 0).all() and frames[0] >= 0 and frames[-1] < clip.frames
        assert np.isfinite(keys.values).all()
        rotations = keys.values[np.repeat(keys.channel == ROTATION, np.diff(offsets))]
        assert (np.einsum("ij,ij->i", rotations, rotations) > 0).all()


def run_cases(original: bytes, tmp_path: Path, cases: int, seed: int) -> dict[str, int]:
    rng = np.random.default_rng(seed)
    path = tmp_path / "mutant.snw"
    outcomes = {"loaded": 0, "refused": 0}
    for case in range(cases):
        mutation = MUTATIONS[case % len(MUTATIONS)]
        data = mutation(bytearray(original), rng)
        path.unlink(missing_ok=True)  # a new file: never truncate one that may still be mapped
        path.write_bytes(data)
        verify = case % 3 != 0
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error")  # a numpy warning escaping is a failure too
                asset = load_asset(path, verify=verify)
        except AssetFormatError as error:
            assert str(path) in str(error), f"case {case} ({mutation.__name__}): {error}"
            outcomes["refused"] += 1
            continue
        except Exception as error:  # pragma: no cover - the failure being tested for
            pytest.fail(f"case {case} ({mutation.__name__}, verify={verify}) escaped with "
                        f"{type(error).__name__}: {error}")
        check_consistent(asset, len(data))
        outcomes["loaded"] += 1
        del asset
    return outcomes


def test_unmutated_file_is_consistent(original: bytes, tmp_path: Path) -> None:
    path = tmp_path / "ok.snw"
    path.write_bytes(original)
    check_consistent(load_asset(path), len(original))


def test_mutated_files_load_consistently_or_raise_asset_format_error(
        original: bytes, tmp_path: Path) -> None:
    outcomes = run_cases(original, tmp_path, cases=2400, seed=20261212)
    assert outcomes["refused"] > 1000  # the mutations do break files
    assert outcomes["loaded"] > 20  # and some survive, to be checked for consistency


def test_mutated_eight_influence_files_load_consistently_or_raise(
        original_wide: bytes, tmp_path: Path) -> None:
    outcomes = run_cases(original_wide, tmp_path, cases=1200, seed=20261213)
    assert outcomes["refused"] > 500 and outcomes["loaded"] > 10


@pytest.mark.slow
@pytest.mark.skipif(os.environ.get("SINEWY_LONG") != "1", reason="long fuzz run: SINEWY_LONG=1")
def test_long_mutation_campaign(original: bytes, original_wide: bytes, tmp_path: Path) -> None:
    for seed in range(8):
        run_cases(original, tmp_path, cases=25_000, seed=seed)
        run_cases(original_wide, tmp_path, cases=5_000, seed=100 + seed)
