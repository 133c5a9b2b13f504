"""Test helpers shared by the asset tests: read a file's section table with plain numpy (not the
reader under test), change a section's bytes, and make a mutated file pass its checksums."""

from __future__ import annotations

import zlib
from dataclasses import replace

import numpy as np
from sinewy.core.assets import Asset
from sinewy.core.assets.layout import HEADER, SECTION
from sinewy.core.assets.synthetic import synthetic_asset


def forge(data: bytearray) -> bytearray:
    """Recompute every checksum (sections, table, header) so a mutation reaches the deeper
    checks instead of the checksum ones."""
    if len(data) < HEADER.itemsize:
        return data
    header = np.frombuffer(bytes(data[:HEADER.itemsize]), HEADER)[0].copy()
    count = int(header["section_count"])
    end = HEADER.itemsize + count * SECTION.itemsize
    if end <= len(data):
        table = np.frombuffer(bytes(data[HEADER.itemsize:end]), SECTION).copy()
        with memoryview(data) as whole:
            table["crc32"] = [zlib.crc32(whole[start:start + size])
                              if start + size <= len(data) else crc for start, size, crc in
                              zip(table["offset"].tolist(), table["size"].tolist(),
                                  table["crc32"].tolist(), strict=True)]
        data[HEADER.itemsize:end] = table.tobytes()
        header["table_crc"] = zlib.crc32(table.tobytes())
    header["header_crc"] = 0
    header["header_crc"] = zlib.crc32(header.tobytes())
    data[:HEADER.itemsize] = header.tobytes()
    return data


def table(data: bytes | bytearray) -> np.ndarray:
    """A copy of the section table (``SECTION`` records) as the header counts it."""
    count = int.from_bytes(data[12:16], "little")
    end = HEADER.itemsize + count * SECTION.itemsize
    return np.frombuffer(bytes(data[HEADER.itemsize:end]), SECTION).copy()


def set_table(data: bytearray, rows: np.ndarray) -> bytearray:
    """``data`` with its table replaced by ``rows`` (the same number of them), forged."""
    data[HEADER.itemsize:HEADER.itemsize + rows.nbytes] = rows.tobytes()
    return forge(data)


def table_end(data: bytes | bytearray) -> int:
    """The offset just past the section table."""
    return HEADER.itemsize + int.from_bytes(data[12:16], "little") * SECTION.itemsize


def section(data: bytes | bytearray, kind: int, owner: int = 0) -> np.void:
    """The table row of section (kind, owner)."""
    rows = table(data)
    return rows[(rows["kind"] == kind) & (rows["owner"] == owner)][0]


def patch(data: bytearray, kind: int, owner: int, at: int, raw: bytes) -> bytearray:
    """``raw`` written ``at`` bytes into section (kind, owner), forged."""
    start = int(section(data, kind, owner)["offset"]) + at
    data[start:start + len(raw)] = raw
    return forge(data)


def replace_metadata(data: bytearray, text: bytes) -> bytearray:
    """The metadata section's bytes replaced by ``text`` padded with spaces (JSON whitespace)
    to the section's size; the file must have been written with enough metadata."""
    row = section(data, 2)  # Kind.METADATA
    size = int(row["size"])
    assert len(text) <= size, f"metadata section of {size} bytes, {len(text)} needed"
    return patch(data, 2, 0, 0, text.ljust(size))


def file_offsets(arrays: list[np.ndarray], data: bytes) -> list[int]:
    """Where in the file each array's bytes are, after checking that every array is a
    read-only view of one read-only buffer that holds exactly the file's bytes ``data`` from a
    16-aligned address (not a map of the file, which a later change to the file could reach)."""
    roots = set()
    offsets = []
    for array in arrays:
        root = array
        while root.base is not None:
            root = root.base
        assert isinstance(root, np.ndarray) and not root.flags.writeable
        assert not array.flags.writeable
        roots.add(id(root))
        lo = root.__array_interface__["data"][0]
        start = lo + -lo % 16
        at = array.__array_interface__["data"][0] - start
        assert 0 <= at <= at + array.nbytes <= len(data) <= root.nbytes
        offsets.append(at)
    if arrays:
        assert len(roots) == 1
        root_bytes = root.tobytes()
        assert root_bytes[start - lo:start - lo + len(data)] == data
    return offsets


def two_skin_asset(**options: object) -> Asset:
    """A synthetic asset with a second mesh (a copy of the first) and its own skin, and room
    in the metadata (``pad``) for crafted JSON."""
    asset = synthetic_asset(**options)
    mesh, skin = asset.meshes[0], asset.skins[0]
    metadata = {**asset.metadata, "pad": "x" * 4096}
    return replace(asset, meshes=[mesh, replace(mesh, name="copy")],
                   skins=[skin, replace(skin, mesh=1)], metadata=metadata)
