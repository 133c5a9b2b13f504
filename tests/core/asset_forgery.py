"""Test helper shared by the asset tests: make a mutated file pass its checksums."""

from __future__ import annotations

import zlib

import numpy as np
from sinewy.core.assets.layout import HEADER, SECTION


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
        for row in table:
            start, size = int(row["offset"]), int(row["size"])
            if start + size <= len(data):
                row["crc32"] = zlib.crc32(data[start:start + size])
        data[HEADER.itemsize:end] = table.tobytes()
        header["table_crc"] = zlib.crc32(table.tobytes())
    header["header_crc"] = 0
    header["header_crc"] = zlib.crc32(header.tobytes())
    data[:HEADER.itemsize] = header.tobytes()
    return data
