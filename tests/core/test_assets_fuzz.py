"""Fuzzing of the .snw reader: every case either loads into an asset that keeps every promise
of the format (``check_consistent``) or raises ``AssetFormatError`` naming the file; nothing
else escapes (not even a warning), nothing crashes and memory stays bounded.

Two kinds of cases. Random mutations (bit flips, truncation, header and table fields, payload
overwrites; most with every checksum recomputed) find what nobody thought of. Crafted attacks,
every checksum recomputed so that they reach the deep checks, each know the outcome they must
have: string-reference bombs, NaN/inf payloads, bad skin weights, two skins on one mesh, deep or
non-finite metadata and bad ``source_to_engine`` matrices, sections inside the header or the
section table, forged truncation, huge counts and offsets.

The campaign runs in a child process (``python test_assets_fuzz.py CONFIG``), so that a crash
(a signal) fails the test naming its case instead of killing the test run, and so that its peak
memory can be measured from a clean start: the child's peak RSS may grow by at most 96 MiB
over the campaign (under an address-space limit, so a regression fails instead of swapping),
and each memory attack's tracemalloc peak must stay below 4x its file's size + 2 MiB.

CI runs about 3200 deterministic cases (15-20 s); SINEWY_LONG=1 runs a longer campaign.
"""

from __future__ import annotations

import json
import sys
import traceback
import tracemalloc
import warnings
import zlib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from asset_forgery import (
    file_offsets,
    forge,
    replace_metadata,
    section,
    set_table,
    table,
    table_end,
    two_skin_asset,
)
from sinewy.core.assets import ROTATION, Asset, AssetFormatError, load_asset, write_asset
from sinewy.core.assets.cli import describe
from sinewy.core.assets.layout import (
    CLIP_RECORD,
    HEADER,
    MESH_RECORD,
    SECTION,
    SKIN_RECORD,
    SPECS,
    STR_REF,
    Kind,
)
from sinewy.core.assets.synthetic import synthetic_asset

Outcome = str | None  # "refused", "loaded", or None (either may be right)
Mutation = Callable[[bytearray, np.random.Generator], bytearray]
Attack = Callable[[bytearray, np.random.Generator], tuple[bytearray, Outcome]]
INTERESTING = [0, 1, 2, 15, 16, 17, 48, 255, 0x7FFF, 0xFFFF, 0x10000, 0x7FFFFFFF, 0xFFFFFFFF,
               2**63 - 1, 2**64 - 1]
TEXT_LIMIT_SLACK = 2**20  # the format's bound: all names together <= the file's size + 1 MiB
METADATA_DEPTH = 64  # the format's bound on metadata nesting
RSS_GROWTH = 96 << 20
PEAK_FACTOR, PEAK_SLACK = 4, 2 << 20


# ---------------------------------------------------------------- random mutations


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
    row = int(rng.integers(len(table(data))))
    name = SECTION.names[rng.integers(len(SECTION.names))]
    start = HEADER.itemsize + row * SECTION.itemsize + SECTION.fields[name][1]
    _overwrite(data, start, SECTION.fields[name][0].itemsize, rng)
    return forge(data) if rng.random() < 0.9 else data


def swap_entries(data: bytearray, rng: np.random.Generator) -> bytearray:
    """Two table entries exchange their offset/size/count (a consistent-looking table lie)."""
    rows = table(data)
    a, b = rng.choice(len(rows), 2, replace=False)
    for name in ("offset", "size", "count"):
        rows[name][[a, b]] = rows[name][[b, a]]
    return set_table(data, rows)


def shuffle_rows(data: bytearray, rng: np.random.Generator) -> bytearray:
    """The table rows in another order, sometimes with one field changed as well: the reader
    may not rely on the writer's order."""
    rows = table(data)
    rows = rows[rng.permutation(len(rows))]
    if rng.random() < 0.5:
        name = SECTION.names[rng.integers(len(SECTION.names))]
        row = rng.integers(len(rows))
        rows[name][row] = (int(rows[name][row]) + int(rng.choice([-16, -1, 1, 16]))) % \
            (1 << (8 * rows.dtype[name].itemsize))
    return set_table(data, rows)


def payload_forged(data: bytearray, rng: np.random.Generator) -> bytearray:
    """Random overwrites inside one section's payload, checksums recomputed: this reaches the
    index and range checks of the loaded asset."""
    rows = table(data)
    row = rows[rng.integers(len(rows))]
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
                             payload_forged, payload_forged, payload_forged, random_block]


# ---------------------------------------------------------------- crafted attacks
# Each returns the forged file and the outcome it must have, decided by simple code of its own.


def _pick(rng: np.random.Generator, values: list[int]) -> int:
    return values[int(rng.integers(len(values)))]


def _payload(data: bytes | bytearray, kind: int, owner: int = 0) -> tuple[int, int]:
    row = section(data, kind, owner)
    return int(row["offset"]), int(row["size"])


def _ref_fields(data: bytes | bytearray) -> list[tuple[int, int]]:
    """(byte offset, record size) of every string reference: node names, materials, and the
    names in the mesh and clip records (the first 8 bytes of each)."""
    places = []
    for row in table(data):
        kind, start, size = int(row["kind"]), int(row["offset"]), int(row["size"])
        if SPECS[Kind(kind)].record == STR_REF:
            places += [(start + at, 8) for at in range(0, size, 8)]
        elif kind in (Kind.MESHES, Kind.CLIPS):
            step = SPECS[Kind(kind)].record.itemsize
            places += [(start + at, step) for at in range(0, size, step)]
    return places


def string_bomb(data: bytearray, rng: np.random.Generator) -> tuple[bytearray, Outcome]:
    """Some or all string references pointed at the longest string, the whole table, a random
    span or past the table: refused exactly when a reference leaves the table or all of them
    together decode more than the file's size + 1 MiB."""
    _, length = _payload(data, Kind.STRINGS)
    places = [at for at, _ in _ref_fields(data)]
    longest = max(places, key=lambda at: int.from_bytes(data[at + 4:at + 8], "little"))
    target = bytes(data[longest:longest + 8])
    share = float(rng.choice([1.0, 0.5, 0.1, 0.01]))
    mode = rng.integers(4)  # the longest string (twice as likely), the whole table, a span
    for at in places:
        if rng.random() >= share:
            continue
        if mode < 2:
            ref = target
        elif mode == 2:
            ref = (0).to_bytes(4, "little") + length.to_bytes(4, "little")
        else:
            start = int(rng.integers(length + 1))
            ref = np.array([start, rng.integers(length - start + 1)], "<u4").tobytes()
        data[at:at + 8] = ref
    if rng.random() < 0.15:  # one reference past the table
        at = places[int(rng.integers(len(places)))]
        data[at:at + 8] = np.array([rng.integers(2**32), rng.integers(2**32)], "<u4").tobytes()
    refs = np.array([np.frombuffer(bytes(data[at:at + 8]), "<u4") for at in places], np.int64)
    outside = bool((refs.sum(axis=1) > length).any())
    too_much = int(refs[:, 1].sum()) > len(data) + TEXT_LIMIT_SLACK
    return forge(data), "refused" if outside or too_much else "loaded"


FLOAT_KINDS = [kind for kind, spec in SPECS.items() if spec.record.base.kind == "f"]
NON_FINITE_F4 = [0x7FC00000, 0x7F800000, 0xFF800000, 0x7F800001, 0xFFFFFFFF]


def nan_payload(data: bytearray, rng: np.random.Generator) -> tuple[bytearray, Outcome]:
    """A NaN or an infinity in a float section, a mesh's matrix or a clip's times."""
    rows = table(data)
    floats = rows[np.isin(rows["kind"], FLOAT_KINDS) & (rows["size"] > 0)]
    choice = rng.integers(len(floats) + 2)
    if choice < len(floats):
        row = floats[choice]
        at = int(row["offset"]) + 4 * int(rng.integers(int(row["size"]) // 4))
        data[at:at + 4] = _pick(rng, NON_FINITE_F4).to_bytes(4, "little")
    elif choice == len(floats):  # mesh record: the geometry_to_node matrix
        start, size = _payload(data, Kind.MESHES)
        record, matrix = MESH_RECORD.itemsize, MESH_RECORD.fields["geometry_to_node"][1]
        at = start + record * int(rng.integers(size // record)) + matrix + \
            4 * int(rng.integers(16))
        data[at:at + 4] = _pick(rng, NON_FINITE_F4).to_bytes(4, "little")
    else:  # clip record: duration, sample rate, source fps, start time (float64)
        start, size = _payload(data, Kind.CLIPS)
        record, first = CLIP_RECORD.itemsize, CLIP_RECORD.fields["duration"][1]
        at = start + record * int(rng.integers(size // record)) + first + \
            8 * int(rng.integers(4))
        data[at:at + 8] = np.float64(rng.choice([np.nan, np.inf, -np.inf])).tobytes()
    return forge(data), "refused"


def bad_weights(data: bytearray, rng: np.random.Generator) -> tuple[bytearray, Outcome]:
    """One vertex's unorm16 weights changed: units moved between two influences or the whole
    weight given to one (the sum stays 65535: loaded), or units added, taken or the row zeroed
    (refused exactly when the row no longer sums to 65535)."""
    skins = table(data)
    owner = int(rng.choice(skins["owner"][skins["kind"] == Kind.SKIN_WEIGHTS]))
    start, size = _payload(data, Kind.SKIN_WEIGHTS, owner)
    record = _payload(data, Kind.SKINS)[0] + SKIN_RECORD.itemsize * owner
    width = int(np.frombuffer(bytes(data[record + 4:record + 8]), "<u4")[0])
    weights = np.frombuffer(bytes(data[start:start + size]), "<u2").reshape(-1, width)
    weights = weights.astype(np.int64)
    row = int(rng.integers(len(weights)))
    change = rng.integers(4)
    if change == 0:
        give, take = rng.choice(width, 2, replace=False)
        units = int(rng.integers(weights[row, take] + 1))
        weights[row, give] += units
        weights[row, take] -= units
    elif change == 1:
        weights[row] = 0
        weights[row, rng.integers(width)] = 65535
    elif change == 2:
        at = int(rng.integers(width))
        weights[row, at] = np.clip(weights[row, at] + rng.choice([-300, -1, 1, 300]), 0, 65535)
    else:
        weights[row] = 0
    bad = int(weights[row].sum()) != 65535
    data[start:start + size] = weights.astype("<u2").tobytes()
    return forge(data), "refused" if bad else "loaded"


def duplicate_skin(data: bytearray, rng: np.random.Generator) -> tuple[bytearray, Outcome]:
    """Both skins on one mesh (refused), or the two skins exchanging their meshes (equal
    vertex counts: a valid file)."""
    start, _ = _payload(data, Kind.SKINS)
    at = [start + SKIN_RECORD.itemsize * i for i in (0, 1)]
    meshes = [int.from_bytes(data[i:i + 4], "little") for i in at]
    swap = rng.random() < 0.25
    new = meshes[::-1] if swap else [meshes[int(rng.integers(2))]] * 2
    for i, mesh in zip(at, new, strict=True):
        data[i:i + 4] = mesh.to_bytes(4, "little")
    return forge(data), "loaded" if swap else "refused"


def _nested(depth: int, rng: np.random.Generator) -> bytes:
    """A JSON object nesting ``depth`` containers (itself the first), lists and objects."""
    inner = b'"leaf"'
    for _ in range(depth - 1):
        inner = b"[" + inner + b"]" if rng.random() < 0.8 else b'{"k":' + inner + b"}"
    return b'{"a":' + inner + b"}"


def _matrix(rng: np.random.Generator) -> tuple[list, bool]:
    """A source_to_engine matrix and whether it is valid (affine, clearly invertible)."""
    choice = rng.integers(6)
    axes = np.eye(3)[rng.permutation(3)] * rng.choice([-1, 1], 3)[:, None]
    matrix = np.eye(4)
    matrix[:3, :3] = axes * 10.0 ** rng.uniform(-3, 3)
    matrix[:3, 3] = rng.normal(size=3)
    if choice == 1:
        matrix[:3, :3] = 0
    elif choice == 2:  # one row a multiple of another: rank 2
        matrix[2, :3] = matrix[0, :3] * rng.uniform(-2, 2)
    elif choice == 3:
        matrix[3, rng.integers(4)] += 1.0
    elif choice == 4:
        return np.eye(3).tolist(), False
    return matrix.tolist(), choice in (0, 5)


def bad_metadata(data: bytearray, rng: np.random.Generator) -> tuple[bytearray, Outcome]:
    """Metadata nested to a random depth, holding a non-finite number, a bad or good
    source_to_engine, or cut short."""
    _, size = _payload(data, Kind.METADATA)
    choice = rng.choice(5, p=[0.35, 0.15, 0.2, 0.15, 0.15])
    if choice == 0:
        depth = int(rng.choice([*range(1, 70), *range(100, 2200, 100)]))
        text = _nested(depth, rng)
        if len(text) > size:
            text = b'{"a":' + b"[" * (depth - 1) + b"]" * (depth - 1) + b"}"
        expected = "refused" if depth > METADATA_DEPTH else "loaded"
    elif choice == 1:
        token = rng.choice([b"NaN", b"Infinity", b"-Infinity", b"1e400", b"-1e999",
                            b"1" + b"0" * 320 + b".0"])
        text = b'{"options":{"x":[1,' + token + b"]}}"
        expected = "refused"
    elif choice in (2, 3):
        matrix, valid = _matrix(rng)
        text = json.dumps({"source": "crafted", "source_to_engine": matrix}).encode()
        expected = "loaded" if valid else "refused"
    else:
        valid = json.dumps({"source": "crafted", "options": {"a": [1, 2.5, None]}}).encode()
        text = valid[:rng.integers(len(valid))]
        expected = None
    return replace_metadata(data, text), expected


def section_in_table(data: bytearray, rng: np.random.Generator) -> tuple[bytearray, Outcome]:
    """A section moved to start inside the header or the section table."""
    rows = table(data)
    row = rng.integers(len(rows))
    rows["offset"][row] = 16 * int(rng.integers(table_end(data) // 16))
    return set_table(data, rows), "refused"


def truncate_forged(data: bytearray, rng: np.random.Generator) -> tuple[bytearray, Outcome]:
    """Cut anywhere after the header with the header's size updated: refused exactly when a
    section no longer fits."""
    rows = table(data)
    cut = int(rng.integers(HEADER.itemsize, len(data)))
    if rng.random() < 0.5:
        cut = max(HEADER.itemsize, cut // 16 * 16)
    if rng.random() < 0.2:  # just the padding after the last section
        cut = int((rows["offset"] + rows["size"]).max())
    fits = table_end(data) <= cut and int((rows["offset"] + rows["size"]).max()) <= cut
    data = data[:cut]
    data[24:32] = cut.to_bytes(8, "little")
    return forge(data), "loaded" if fits else "refused"


def huge_fields(data: bytearray, rng: np.random.Generator) -> tuple[bytearray, Outcome]:
    """A huge count (with the size that matches it), offset or size in one entry, or a huge
    section count in the header."""
    rows = table(data)
    row = rng.integers(len(rows))
    choice = rng.integers(4)
    if choice == 0:
        count = _pick(rng, [2**28, 2**31, 2**32 - 1])
        rows["count"][row] = count
        rows["size"][row] = count * SPECS[Kind(int(rows["kind"][row]))].record.itemsize % 2**64
    elif choice == 1:
        rows["offset"][row] = _pick(rng, [2**40, 2**63, 2**64 - 16])
    elif choice == 2:
        rows["size"][row] = _pick(rng, [2**40, 2**64 - 16])
    else:
        data[12:16] = _pick(rng, [2**20, 2**31, 2**32 - 1]).to_bytes(4, "little")
        return forge(data), "refused"
    return set_table(data, rows), "refused"


ATTACKS: dict[str, Attack] = {
    "string_bomb": string_bomb, "nan_payload": nan_payload, "bad_weights": bad_weights,
    "duplicate_skin": duplicate_skin, "bad_metadata": bad_metadata,
    "section_in_table": section_in_table, "truncate_forged": truncate_forged,
    "huge_fields": huge_fields,
}
MEMORY_ATTACKS = {"string_bomb", "bad_metadata", "huge_fields"}  # peak measured per case


# ---------------------------------------------------------------- what a load promises


def _depth(value: object) -> int:
    if isinstance(value, dict):
        value = list(value.values())
    if isinstance(value, list):
        return 1 + max(map(_depth, value), default=0)
    return 0


def check_consistent(asset: Asset, data: bytes, path: Path, describe_it: bool = True) -> None:
    """What a successful load promises the runtime: every array a view of one buffer of the
    file's bytes, after the section table; every index in range; every float finite; skin
    weights normalised, one skin per mesh; names within the text bound; metadata strict JSON
    of bounded depth with an invertible source_to_engine; and (``describe_it``, for a file that
    passes its checksums) ``sinewy asset info --json`` prints strict JSON."""
    nodes = asset.nodes
    n = len(nodes.names)
    arrays = [v for item in [nodes, *asset.meshes, *asset.skins, *asset.clips]
              for v in vars(item).values() if isinstance(v, np.ndarray)]
    offsets = file_offsets(arrays, data)
    assert min(offsets, default=table_end(data)) >= table_end(data)  # not in the header/table
    for array in arrays:
        assert array.dtype.kind != "f" or np.isfinite(array).all()
    assert (nodes.parents < np.arange(n)).all() and (nodes.parents >= -1).all()
    for array in (nodes.translation, nodes.rotation, nodes.scale, nodes.is_bone):
        assert len(array) == n
    names = [*nodes.names, *(m.name for m in asset.meshes), *(c.name for c in asset.clips),
             *(name for m in asset.meshes for name in m.materials)]
    assert sum(len(name.encode()) for name in names) <= len(data) + TEXT_LIMIT_SLACK
    for mesh in asset.meshes:
        v = len(mesh.positions)
        assert 0 <= mesh.node < n and len(mesh.normals) == v == len(mesh.uvs)
        assert mesh.indices.size == 0 or int(mesh.indices.max()) < v
        corners = mesh.corner_vertices
        assert corners is None or corners.size == 0 or int(corners.max()) < v
        for first, count, material in mesh.submeshes.tolist():
            assert 0 <= first <= first + count <= len(mesh.indices)
            assert -1 <= material < len(mesh.materials)
    assert len({skin.mesh for skin in asset.skins}) == len(asset.skins)
    for skin in asset.skins:
        v = len(asset.meshes[skin.mesh].positions)
        assert skin.influences in (4, 8) and skin.joints.shape == (v, skin.influences)
        assert skin.weights.shape == skin.joints.shape
        assert skin.joints.size == 0 or int(skin.joints.max()) < len(skin.bones)
        assert len(skin.inverse_bind) == len(skin.bones)
        assert ((skin.bones >= 0) & (skin.bones < n)).all()
        assert (skin.weights >= 0).all()
        assert (np.abs(skin.weights.astype(np.float64).sum(axis=1) - 1) <= 1e-3).all()
    for clip in asset.clips:
        assert np.isfinite([clip.duration, clip.sample_rate, clip.source_fps,
                            clip.start_time]).all()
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
    metadata = dict(asset.metadata)
    matrix = metadata.pop("source_to_engine", np.eye(4))
    assert _depth(metadata) <= METADATA_DEPTH  # the object itself is the first level
    json.dumps(metadata, allow_nan=False)
    assert np.array_equal(matrix[3], [0, 0, 0, 1]) and np.isfinite(np.linalg.inv(matrix)).all()
    if describe_it:
        json.dumps(describe(str(path)), indent=2, allow_nan=False)


# ---------------------------------------------------------------- the campaign


def bases(folder: Path) -> dict[str, bytes]:
    """The files the cases start from: two meshes with a skin each (4 or 8 influences), two
    clips (float and quantised) and room in the metadata; and one of 202 nodes, one with a
    32 KiB name, for the string-reference bombs."""
    assets = {"four": two_skin_asset(vertices=150, bones=8, keys=300, clips=2, seed=11),
              "eight": two_skin_asset(vertices=150, bones=8, keys=300, clips=2, influences=8,
                                      seed=12),
              "names": synthetic_asset(vertices=16, bones=200, keys=20, clips=1, seed=13)}
    assets["names"].nodes.names[7] = "x" * 32768
    out = {}
    for name, asset in assets.items():
        write_asset(folder / f"{name}.snw", asset)
        out[name] = (folder / f"{name}.snw").read_bytes()
    return out


def run_case(path: Path, data: bytes, verify: bool, traced: bool,
             describe_it: bool) -> tuple[str, int]:
    """Write ``data`` to a new file at ``path`` and load it: ("loaded" | "refused", the
    tracemalloc peak of the load or 0); anything else escaping raises."""
    path.unlink(missing_ok=True)  # a new file: never rewrite one a load may still use
    path.write_bytes(data)
    asset, peak = None, 0
    if traced:
        tracemalloc.start()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a numpy warning escaping is a failure too
            asset = load_asset(path, verify=verify)
    except AssetFormatError as error:
        if str(path) not in str(error):
            raise AssertionError(f"the error does not name the file: {error}") from None
    finally:
        if traced:
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
    if asset is None:
        return "refused", peak
    check_consistent(asset, data, path, describe_it and verify)
    return "loaded", peak


def campaign(folder: Path, random_cases: dict[str, int], attack_cases: dict[str, int],
             seed: int) -> dict[str, object]:
    """Run the cases; returns the outcome counts, the failures (at most 20, each naming its
    case) and the largest tracemalloc peak of a memory attack (bytes, and its file's size)."""
    files = bases(folder)
    rng = np.random.default_rng(seed)
    path = folder / "case.snw"
    counts: dict[str, dict[str, int]] = {}
    failures: list[str] = []
    worst = [0, 0]
    plan = [(f"random:{base}", base, None) for base, cases in random_cases.items()
            for _ in range(cases)]
    plan += [(f"{name}:{base}", base, name) for name, cases in attack_cases.items()
             for base in (("names",) if name == "string_bomb" else ("four", "eight"))
             for _ in range(cases // (1 if name == "string_bomb" else 2))]
    for case, (label, base, attack) in enumerate(plan):
        print(case, label, flush=True)  # the parent names the case a crash stopped at
        expected: Outcome = None
        if attack is None:
            data = MUTATIONS[case % len(MUTATIONS)](bytearray(files[base]), rng)
        else:
            data, expected = ATTACKS[attack](bytearray(files[base]), rng)
        data = bytes(data)
        verify = case % 3 != 0
        try:
            outcome, peak = run_case(path, data, verify, attack in MEMORY_ATTACKS,
                                     attack is not None or case % 4 == 1)
            if expected is not None and outcome != expected:
                raise AssertionError(f"expected {expected}, got {outcome}")
            if peak > PEAK_FACTOR * len(data) + PEAK_SLACK:
                raise AssertionError(f"peak memory {peak} bytes for a {len(data)}-byte file")
            worst = max(worst, [peak, len(data)])
        except Exception as error:  # every escape is a failure to report
            where = traceback.extract_tb(error.__traceback__)[-1]
            failures.append(f"case {case} ({label}, verify={verify}, crc32 "
                            f"{zlib.crc32(data):#010x}): {type(error).__name__}: {error} "
                            f"({Path(where.filename).name}:{where.lineno}: {where.line})")
            outcome = "failed"
        counts.setdefault(label, {}).setdefault(outcome, 0)
        counts[label][outcome] += 1
    return {"counts": counts, "failures": failures[:20], "failed": len(failures),
            "largest_peak": worst}


def run_campaign(random_cases: dict[str, int], attack_cases: dict[str, int], seed: int,
                 timeout: float) -> dict:
    from campaign import run_child

    config = {"random": random_cases, "attacks": attack_cases, "seed": seed}
    return run_child(__file__, config, timeout, RSS_GROWTH)


# ---------------------------------------------------------------- the tests

ATTACK_CASES = {"string_bomb": 120, "nan_payload": 160, "bad_weights": 160,
                "duplicate_skin": 60, "bad_metadata": 200, "section_in_table": 120,
                "truncate_forged": 120, "huge_fields": 120}


@pytest.fixture(scope="module")
def original(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    return bases(tmp_path_factory.mktemp("fuzz"))["four"]


def test_unmutated_files_are_consistent(tmp_path: Path) -> None:
    for name, data in bases(tmp_path).items():
        path = tmp_path / f"{name}.snw"
        check_consistent(load_asset(path), data, path)


def test_each_attack_reaches_the_check_it_aims_at(original: bytes, tmp_path: Path) -> None:
    """The crafted attacks are forged well: each attack's refusals name what it attacked."""
    rng = np.random.default_rng(5)
    aimed = {"nan_payload": "finite", "bad_weights": "weights",
             "duplicate_skin": "already has a skin", "section_in_table": "aligned span",
             "huge_fields": "section table", "string_bomb": "string"}
    for name, words in aimed.items():
        messages = []
        for _ in range(20):
            data, expected = ATTACKS[name](bytearray(original), rng)
            if expected == "refused":
                path = tmp_path / "aimed.snw"
                path.write_bytes(bytes(data))
                with pytest.raises(AssetFormatError) as error:
                    load_asset(path)
                messages.append(str(error.value))
        assert messages and all(words in m for m in messages), (name, messages)


def test_fuzz_campaign_in_a_child_process() -> None:
    """Random mutations and every crafted attack: 0 escapes, 0 crashes, bounded memory, and
    every crafted case with the outcome it must have."""
    result = run_campaign({"four": 1000, "eight": 400}, ATTACK_CASES, seed=20261212,
                          timeout=240)
    counts = result["counts"]
    random = counts["random:four"]
    assert random.get("refused", 0) > 400 and random.get("loaded", 0) > 10, random
    for name in ATTACKS:  # both outcomes are met where both are possible
        outcomes = {o for label, c in counts.items() if label.startswith(name) for o in c}
        assert "refused" in outcomes, (name, outcomes)
    for name in ("string_bomb", "bad_weights", "duplicate_skin", "bad_metadata",
                 "truncate_forged"):
        assert any("loaded" in c for label, c in counts.items() if label.startswith(name)), name
    assert result["largest_peak"][0] > 0


def test_rotating_seed_campaign() -> None:
    """The same campaign with this run's seed (``tests/campaign.py``): a bounded part in every
    run, four long rounds under SINEWY_LONG=1; 0 escapes, 0 crashes, bounded memory."""
    from campaign import cases, seed

    for round_ in range(cases(4, 1)):
        run_campaign({"four": cases(20_000, 300), "eight": cases(5_000, 100)},
                     {name: cases(10 * count, count // 4) for name, count in ATTACK_CASES.items()},
                     seed=seed(round_), timeout=cases(3600, 240))


if __name__ == "__main__":
    sys.path.insert(1, str(Path(__file__).parent.parent))  # tests/, for campaign
    from campaign import serve

    serve(json.loads(sys.argv[1]), address_space=1 << 30, warm=bases,
          run=lambda folder, c: campaign(folder, c["random"], c["attacks"], c["seed"]))
