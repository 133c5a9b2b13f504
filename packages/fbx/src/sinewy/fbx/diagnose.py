"""Why an FBX file failed to load: a structural check that names the offset and what was expected.

The reader only says "Failed to load"; when it does, this walks the file's container layer (binary
node records and their properties, zlib arrays included; or ASCII braces) to point at the first
place where the file stops being an FBX.
"""

from __future__ import annotations

import struct
import zlib

BINARY_MAGIC = b"Kaydara FBX Binary  \x00"
_HEADER = len(BINARY_MAGIC) + 2 + 4
_SCALAR = {b"Y": 2, b"C": 1, b"I": 4, b"F": 4, b"D": 8, b"L": 8}
_ARRAY = {b"f": 4, b"d": 8, b"l": 8, b"i": 4, b"b": 1}
_MAX_DEPTH = 64


class _Problem(Exception):
    pass


def diagnose(data: bytes) -> str:
    """A one-line description of the first structural problem of an FBX file's bytes, or ''."""
    if data.startswith(BINARY_MAGIC):
        try:
            _check_binary(data)
        except _Problem as problem:
            return str(problem)
        return ""
    if data[:2] == b"\xef\xbb" or data.lstrip()[:1] in (b";", b"F", b"{"):
        return _check_ascii(data)
    head = data[:20]
    return (f"offset 0: expected {BINARY_MAGIC[:-1].decode()!r} or an ASCII FBX header, "
            f"found {head!r}")


def _check_binary(data: bytes) -> None:
    if len(data) < _HEADER:
        raise _Problem(f"offset {len(data)}: file ends inside the {_HEADER}-byte header")
    version = struct.unpack_from("<I", data, 23)[0]
    wide = version >= 7500
    end = _records(data, _HEADER, len(data), wide, 0)
    if end is None:
        raise _Problem(f"offset {len(data)}: file ends before the top-level null record "
                       "(truncated)")


def _records(data: bytes, offset: int, limit: int, wide: bool, depth: int) -> int | None:
    """Check the node records in ``[offset, limit)``; the offset after the null record."""
    fmt, size = ("<QQQB", 25) if wide else ("<IIIB", 13)
    if depth > _MAX_DEPTH:
        raise _Problem(f"offset {offset}: records nested more than {_MAX_DEPTH} deep")
    while offset + size <= limit:
        end, count, props_len, name_len = struct.unpack_from(fmt, data, offset)
        if end == 0 and count == 0 and props_len == 0 and name_len == 0:
            return offset + size
        name_at = offset + size
        name = _printable(data[name_at:name_at + name_len])
        if end <= offset or end > limit:
            raise _Problem(f"offset {offset}: node {name!r} ends at {end}, expected an end "
                           f"within {offset + size}..{limit}"
                           + (" (truncated)" if end > len(data) else ""))
        props_at = name_at + name_len
        children = props_at + props_len
        if children > end:
            raise _Problem(f"offset {props_at}: node {name!r} properties ({props_len} bytes) "
                           f"run past the node's end at {end}")
        _properties(data, props_at, children, count, name)
        if children < end and _records(data, children, end, wide, depth + 1) is None:
            raise _Problem(f"offset {end}: node {name!r} children lack their null record")
        offset = end
    return None


def _properties(data: bytes, offset: int, limit: int, count: int, node: str) -> None:
    for index in range(count):
        if offset >= limit:
            raise _Problem(f"offset {offset}: node {node!r} property {index} of {count} is "
                           "missing")
        code = data[offset:offset + 1]
        at = offset + 1
        if code in _SCALAR:
            offset = at + _SCALAR[code]
        elif code in (b"S", b"R"):
            offset = at + 4 + _u32(data, at, limit, node)
        elif code in _ARRAY:
            length = _u32(data, at, limit, node)
            encoding = _u32(data, at + 4, limit, node)
            stored = _u32(data, at + 8, limit, node)
            payload = data[at + 12:at + 12 + stored]
            if len(payload) < stored or at + 12 + stored > limit:
                raise _Problem(f"offset {at}: node {node!r} array of {stored} bytes runs past "
                               f"{limit}")
            expected = length * _ARRAY[code]
            if encoding == 1:
                try:
                    raw = zlib.decompress(payload)
                except zlib.error as error:
                    raise _Problem(f"offset {at + 12}: node {node!r} zlib array is corrupt "
                                   f"({error})") from None
                if len(raw) != expected:
                    raise _Problem(f"offset {at}: node {node!r} array holds {len(raw)} bytes, "
                                   f"expected {length} x {_ARRAY[code]}")
            elif encoding == 0 and stored != expected:
                raise _Problem(f"offset {at}: node {node!r} array is {stored} bytes, expected "
                               f"{length} x {_ARRAY[code]}")
            elif encoding not in (0, 1):
                raise _Problem(f"offset {at + 4}: node {node!r} array encoding {encoding}, "
                               "expected 0 or 1")
            offset = at + 12 + stored
        else:
            raise _Problem(f"offset {offset}: node {node!r} property type {code!r}, expected "
                           "one of YCIFDLSRfdlib")
        if offset > limit:
            raise _Problem(f"offset {offset}: node {node!r} property {index} runs past {limit}")


def _printable(raw: bytes) -> str:
    text = raw[:40].decode("latin-1")
    if text.isprintable() and len(raw) <= 40:
        return text
    return f"<{len(raw)} bytes: {raw[:12].hex()}...>"


def _u32(data: bytes, offset: int, limit: int, node: str) -> int:
    if offset + 4 > limit:
        raise _Problem(f"offset {offset}: node {node!r} property header runs past {limit}")
    return struct.unpack_from("<I", data, offset)[0]


def _check_ascii(data: bytes) -> str:
    depth = 0
    for line_number, line in enumerate(data.split(b"\n"), start=1):
        text = line.split(b";", 1)[0] if not line.lstrip().startswith(b'"') else line
        depth += text.count(b"{") - text.count(b"}")
        if depth < 0:
            return f"line {line_number}: '}}' without a matching '{{'"
    if depth > 0:
        return f"end of file: {depth} '{{' blocks left open (truncated)"
    return ""
