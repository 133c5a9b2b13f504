"""A glTF 2.0 document: the JSON, its buffers (GLB chunk, ``.bin`` files inside the file's
folder, ``data:`` URIs) and accessors decoded as numpy views over them (one array per
accessor, never a Python object per element). Every check names the file and the field."""

from __future__ import annotations

import base64
import binascii
import json
import struct
import urllib.parse
from pathlib import Path, PurePosixPath
from typing import Any

import numpy as np

from .errors import GltfError

GLB_MAGIC, JSON_CHUNK, BIN_CHUNK = b"glTF", 0x4E4F534A, 0x004E4942
#: componentType -> little-endian dtype.
COMPONENTS = {5120: np.dtype("i1"), 5121: np.dtype("u1"), 5122: np.dtype("<i2"),
              5123: np.dtype("<u2"), 5125: np.dtype("<u4"), 5126: np.dtype("<f4")}
#: accessor type -> (columns, rows): a matrix is stored column by column.
SHAPES = {"SCALAR": (1, 1), "VEC2": (1, 2), "VEC3": (1, 3), "VEC4": (1, 4),
          "MAT2": (2, 2), "MAT3": (3, 3), "MAT4": (4, 4)}
#: The largest file (and buffer) read: 2 GiB, as GLB's 32-bit lengths allow.
MAX_BYTES = 1 << 31
#: The most bytes an accessor without a buffer view (all zeros, or sparse over zeros) may
#: decode to: such an accessor costs no bytes in the file, so its size is bounded here.
MAX_ZERO_BYTES = 1 << 26


class Document:
    """The JSON of a ``.gltf``/``.glb`` and its buffers, read on first use."""

    def __init__(self, path: Path, gltf: dict[str, Any], binary: memoryview | None) -> None:
        self.path, self.json, self.binary = path, gltf, binary
        self._buffers: dict[int, memoryview] = {}

    # ---------------------------------------------------------------------------- reading

    @classmethod
    def read(cls, path: str | Path) -> Document:
        """Parse a ``.glb`` (by its magic) or ``.gltf`` (JSON) file."""
        path = Path(path)
        try:
            size = path.stat().st_size
            if size > MAX_BYTES:
                raise GltfError(f"{path}: {size} bytes, expected at most {MAX_BYTES}")
            data = path.read_bytes()
        except OSError as error:
            raise GltfError(f"{path}: cannot read: {error.strerror or error}") from None
        if data[:4] == GLB_MAGIC:
            text, binary = _glb_chunks(path, data)
        else:
            text, binary = data, None
        try:
            gltf = json.loads(text)
        except (UnicodeDecodeError, json.JSONDecodeError) as error:
            raise GltfError(f"{path}: JSON: not valid JSON ({error})") from None
        except RecursionError:
            raise GltfError(f"{path}: JSON: nested too deeply, expected a glTF document"
                            ) from None
        if not isinstance(gltf, dict):
            raise GltfError(f"{path}: JSON: expected an object at the top")
        version = str(_get(gltf, "asset", dict, path, "asset").get("version", ""))
        if not version.startswith("2."):
            raise GltfError(f"{path}: asset.version {version!r}: expected 2.x (glTF 2.0)")
        return cls(path, gltf, binary)

    def fail(self, field: str, expected: str) -> GltfError:
        """The one-line error naming this file and ``field``."""
        return GltfError(f"{self.path}: {field}: {expected}")

    def items(self, key: str) -> list[Any]:
        """The top-level array ``key`` (empty when absent)."""
        value = self.json.get(key, [])
        if not isinstance(value, list):
            raise self.fail(key, "expected an array")
        return value

    def item(self, key: str, index: Any, field: str) -> dict[str, Any]:
        """Element ``index`` of the top-level array ``key``, ``field`` naming the reference."""
        array = self.items(key)
        if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < len(array):
            raise self.fail(field, f"{index!r} is not an index into {key} (0..{len(array) - 1})")
        value = array[index]
        if not isinstance(value, dict):
            raise self.fail(f"{key}[{index}]", "expected an object")
        return value

    def number(self, value: Any, field: str, *, low: float = -np.inf,
               high: float = np.inf) -> float:
        """``value`` as a finite number in ``[low, high]``."""
        if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                not np.isfinite(value) or not low <= value <= high:
            raise self.fail(field, f"{value!r}: expected a finite number in [{low}, {high}]")
        return float(value)

    def vector(self, value: Any, width: int, field: str) -> np.ndarray:
        """``value`` as a float64 vector of ``width`` finite numbers."""
        if not isinstance(value, list) or len(value) != width:
            raise self.fail(field, f"expected {width} numbers")
        return np.array([self.number(v, f"{field}[{i}]") for i, v in enumerate(value)])

    def integer(self, value: Any, field: str, *, low: int = 0, high: int = MAX_BYTES) -> int:
        """``value`` as a whole number in ``[low, high]``."""
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise self.fail(field, f"{value!r}: expected a whole number in {low}..{high}")
        return value

    # ---------------------------------------------------------------------------- buffers

    def buffer(self, index: int, field: str) -> memoryview:
        """The bytes of buffer ``index`` (at least its ``byteLength``)."""
        if index in self._buffers:
            return self._buffers[index]
        buffer = self.item("buffers", index, field)
        where = f"buffers[{index}]"
        length = self.integer(buffer.get("byteLength"), f"{where}.byteLength")
        uri = buffer.get("uri")
        if uri is None:
            if index != 0 or self.binary is None:
                raise self.fail(f"{where}.uri", "missing (only a GLB's first buffer has none)")
            data = self.binary
        else:
            data = memoryview(self.uri_bytes(uri, f"{where}.uri", length))
        if len(data) < length:
            raise self.fail(f"{where}.byteLength", f"{length}, but the data holds {len(data)} "
                                                   "bytes")
        self._buffers[index] = data
        return data

    def uri_bytes(self, uri: Any, field: str, limit: int = MAX_BYTES) -> bytes:
        """The bytes a ``uri`` names: a ``data:`` URI, or a file inside this file's folder
        (percent-escapes decoded; absolute paths, other schemes and ``..`` out are refused)."""
        if not isinstance(uri, str):
            raise self.fail(field, "expected a string")
        if uri.startswith("data:"):
            head, comma, payload = uri.partition(",")
            if not comma or not head.endswith(";base64"):
                raise self.fail(field, "a data: URI, expected base64 (data:...;base64,...)")
            try:
                return base64.b64decode(payload, validate=True)
            except (binascii.Error, ValueError):
                raise self.fail(field, "a data: URI whose base64 does not decode") from None
        name = urllib.parse.unquote(uri)
        parsed = urllib.parse.urlsplit(uri)
        pure = PurePosixPath(name.replace("\\", "/"))
        if parsed.scheme or pure.is_absolute() or (len(name) > 1 and name[1] == ":"):
            raise self.fail(field, f"{uri!r}: expected a relative path inside the file's "
                                   "folder (absolute paths and URLs are not read)")
        folder = self.path.parent.resolve()
        target = (folder / pure).resolve()
        if not target.is_relative_to(folder):
            raise self.fail(field, f"{uri!r}: expected a path inside the file's folder "
                                   f"{folder}")
        try:
            if not target.is_file():
                raise self.fail(field, f"{uri!r}: no such file beside {self.path.name}")
            with open(target, "rb") as source:
                return source.read(limit)
        except OSError as error:
            raise self.fail(field, f"{uri!r}: cannot read: {error.strerror or error}") from None

    def view(self, index: Any, field: str) -> tuple[memoryview, int, int, int | None]:
        """``(buffer, byteOffset, byteLength, byteStride)`` of buffer view ``index``."""
        view = self.item("bufferViews", index, field)
        where = f"bufferViews[{index}]"
        data = self.buffer(view.get("buffer"), f"{where}.buffer")
        offset = self.integer(view.get("byteOffset", 0), f"{where}.byteOffset")
        length = self.integer(view.get("byteLength"), f"{where}.byteLength")
        if offset + length > len(data):
            raise self.fail(where, f"bytes {offset}..{offset + length} run past its buffer "
                                   f"({len(data)} bytes)")
        stride = view.get("byteStride")
        if stride is not None:
            stride = self.integer(stride, f"{where}.byteStride", low=4, high=252)
        return data, offset, length, stride

    def view_bytes(self, index: Any, field: str) -> bytes:
        """The bytes of buffer view ``index`` (an image's, say)."""
        data, offset, length, _ = self.view(index, field)
        return bytes(data[offset:offset + length])

    # ---------------------------------------------------------------------------- accessors

    def accessor(self, index: Any, field: str) -> np.ndarray:
        """Accessor ``index`` decoded: ``(count, width)`` (``(count, rows, columns)`` for
        matrices, row-major), float32 for float and ``normalized`` components, else the stored
        integer type; sparse substitutions applied. A new array, safe to modify."""
        accessor = self.item("accessors", index, field)
        where = f"accessors[{index}]"
        dtype = _lookup(COMPONENTS, accessor.get("componentType"))
        if dtype is None:
            raise self.fail(f"{where}.componentType", f"{accessor.get('componentType')!r}: "
                            f"expected one of {sorted(COMPONENTS)}")
        shape = _lookup(SHAPES, accessor.get("type"))
        if shape is None:
            raise self.fail(f"{where}.type", f"{accessor.get('type')!r}: expected one of "
                            f"{sorted(SHAPES)}")
        count = self.integer(accessor.get("count"), f"{where}.count", low=1)
        normalized = accessor.get("normalized", False) is True
        if normalized and dtype.kind == "f":
            raise self.fail(f"{where}.normalized", "true for float components, expected false")
        values = self._dense(accessor, where, dtype, shape, count)
        sparse = accessor.get("sparse")
        if sparse is not None:
            self._apply_sparse(sparse, f"{where}.sparse", values, dtype, shape, count)
        if normalized:
            values = _normalize(values)
        elif dtype.kind == "f" and not np.isfinite(values).all():
            raise self.fail(where, "holds NaN or infinite values, expected finite numbers")
        columns, rows = shape
        if columns > 1:
            return np.ascontiguousarray(values.reshape(count, columns, rows).swapaxes(1, 2))
        return values.reshape(count, rows)

    def _dense(self, accessor: dict[str, Any], where: str, dtype: np.dtype,
               shape: tuple[int, int], count: int) -> np.ndarray:
        columns, rows = shape
        if "bufferView" not in accessor:
            size = count * columns * rows * dtype.itemsize
            if size > MAX_ZERO_BYTES:
                raise self.fail(f"{where}.count", f"{count} elements without a bufferView "
                                f"({size} bytes of zeros), expected at most {MAX_ZERO_BYTES} "
                                "bytes")
            return np.zeros((count, columns * rows), dtype.newbyteorder("="))
        return self._strided(accessor.get("bufferView"), f"{where}.bufferView",
                             self.integer(accessor.get("byteOffset", 0), f"{where}.byteOffset"),
                             dtype, shape, count)

    def _strided(self, view_index: Any, where: str, start: int, dtype: np.dtype,
                 shape: tuple[int, int], count: int) -> np.ndarray:
        """``count`` elements at ``start`` in a buffer view, as a native-order copy."""
        data, offset, length, stride = self.view(view_index, where)
        columns, rows = shape
        size = dtype.itemsize
        column_bytes = -(-rows * size // 4) * 4 if columns > 1 else rows * size
        element = columns * column_bytes
        stride = stride or element
        if start % size or stride % size:
            raise self.fail(where, f"offset {start} / stride {stride} not a multiple of the "
                                   f"component size {size}")
        if stride < element:
            raise self.fail(where, f"byteStride {stride}, expected >= the element size "
                                   f"{element}")
        end = start + stride * (count - 1) + element
        if end > length:
            raise self.fail(where, f"{count} elements from byte {start} need {end} bytes, the "
                                   f"buffer view has {length}")
        view = np.ndarray((count, columns, rows), dtype, buffer=data, offset=offset + start,
                          strides=(stride, column_bytes, size))
        return view.reshape(count, columns * rows).astype(dtype.newbyteorder("="))

    def _apply_sparse(self, sparse: Any, where: str, values: np.ndarray, dtype: np.dtype,
                      shape: tuple[int, int], count: int) -> None:
        if not isinstance(sparse, dict):
            raise self.fail(where, "expected an object")
        changed = self.integer(sparse.get("count"), f"{where}.count", low=1, high=count)
        indices, substitutes = sparse.get("indices"), sparse.get("values")
        if not isinstance(indices, dict) or not isinstance(substitutes, dict):
            raise self.fail(where, "expected indices and values objects")
        index_type = _lookup(COMPONENTS, indices.get("componentType"))
        if index_type is None or index_type.kind != "u":
            raise self.fail(f"{where}.indices.componentType",
                            f"{indices.get('componentType')!r}: expected 5121, 5123 or 5125")
        rows = self._strided(indices.get("bufferView"), f"{where}.indices.bufferView",
                             self.integer(indices.get("byteOffset", 0),
                                          f"{where}.indices.byteOffset"),
                             index_type, (1, 1), changed)[:, 0].astype(np.int64)
        if rows.max() >= count or (len(rows) > 1 and np.any(np.diff(rows) <= 0)):
            raise self.fail(f"{where}.indices", f"expected strictly increasing indices below "
                                                f"the count {count}")
        values[rows] = self._strided(substitutes.get("bufferView"),
                                     f"{where}.values.bufferView",
                                     self.integer(substitutes.get("byteOffset", 0),
                                                  f"{where}.values.byteOffset"),
                                     dtype, shape, changed)


def _lookup(table: dict[Any, Any], key: Any) -> Any:
    """``table[key]``, or None for a key of any other type (a list where a number belongs)."""
    return table.get(key) if isinstance(key, (int, str)) and not isinstance(key, bool) else None


def _normalize(values: np.ndarray) -> np.ndarray:
    """Normalized integers to float32 as the spec says (signed: ``max(c / MAX, -1)``)."""
    info = np.iinfo(values.dtype)
    scaled = values.astype(np.float32) / np.float32(info.max)
    return np.maximum(scaled, np.float32(-1.0)) if info.min < 0 else scaled


def _get(parent: dict[str, Any], key: str, kind: type, path: Path, field: str) -> Any:
    value = parent.get(key)
    if not isinstance(value, kind):
        raise GltfError(f"{path}: {field}: expected {'an object' if kind is dict else kind}")
    return value


def _glb_chunks(path: Path, data: bytes) -> tuple[bytes, memoryview | None]:
    """The JSON chunk and the BIN chunk (if any) of a GLB, with every length checked."""
    if len(data) < 20:
        raise GltfError(f"{path}: GLB header: {len(data)} bytes, expected at least 20")
    _, version, length = struct.unpack_from("<4sII", data, 0)
    if version != 2:
        raise GltfError(f"{path}: GLB header version {version}: expected 2")
    if length != len(data):
        raise GltfError(f"{path}: GLB header length {length}: the file has {len(data)} bytes")
    chunks: list[tuple[int, memoryview]] = []
    at = 12
    whole = memoryview(data)
    while at < length:
        if at + 8 > length:
            raise GltfError(f"{path}: GLB chunk {len(chunks)}: header runs past the end")
        size, kind = struct.unpack_from("<II", data, at)
        if at + 8 + size > length:
            raise GltfError(f"{path}: GLB chunk {len(chunks)} length {size}: runs past the "
                            f"end of the file ({length - at - 8} bytes left)")
        chunks.append((kind, whole[at + 8:at + 8 + size]))
        at += 8 + size
    if not chunks or chunks[0][0] != JSON_CHUNK:
        raise GltfError(f"{path}: GLB chunk 0: expected the JSON chunk first")
    binary = chunks[1][1] if len(chunks) > 1 and chunks[1][0] == BIN_CHUNK else None
    return bytes(chunks[0][1]), binary
