"""Hand-made image files for the hostile-input tests: PNGs whose header states any size (a
decompression bomb is a small file whose pixels are mostly zeros, or a header that lies)."""

from __future__ import annotations

import struct
import zlib


def _chunk(kind: bytes, body: bytes) -> bytes:
    return struct.pack(">I", len(body)) + kind + body + struct.pack(
        ">I", zlib.crc32(kind + body) & 0xFFFFFFFF)


def png(width: int, height: int, *, rows: int | None = None, colour: int = 0) -> bytes:
    """A grey 8-bit PNG whose header says ``width`` x ``height``, with ``rows`` rows of pixel
    data (all of them by default; fewer makes a truncated file), every pixel ``colour``.
    Compressed as a stream, so a huge zero image costs little memory to make."""
    rows = height if rows is None else rows
    packer = zlib.compressobj(9)
    parts = []
    if rows:
        line = b"\0" + bytes([colour]) * width
        block = max(1, (1 << 22) // len(line))
        for start in range(0, rows, block):
            parts.append(packer.compress(line * min(block, rows - start)))
    parts.append(packer.flush())
    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", header) + _chunk(b"IDAT", b"".join(parts))
            + _chunk(b"IEND", b""))
