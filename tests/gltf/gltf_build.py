"""Small glTF files built in the tests: a ``Builder`` holds the JSON and one binary buffer, adds
accessors (tightly packed, interleaved with a stride, sparse, normalized integers) and writes
a ``.glb`` or a ``.gltf`` (with a ``.bin`` beside it, or a ``data:`` URI). Independent of the
reader under test: plain ``struct``/numpy byte layout as the spec describes it."""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path
from typing import Any

import numpy as np

TYPES = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4", 16: "MAT4"}
COMPONENT = {np.dtype("i1"): 5120, np.dtype("u1"): 5121, np.dtype("i2"): 5122,
             np.dtype("u2"): 5123, np.dtype("u4"): 5125, np.dtype("f4"): 5126}


class Builder:
    """A glTF document under construction."""

    def __init__(self) -> None:
        self.json: dict[str, Any] = {"asset": {"version": "2.0"}, "buffers": [],
                                     "bufferViews": [], "accessors": []}
        self.data = bytearray()

    def _align(self) -> None:
        self.data += b"\0" * (-len(self.data) % 4)

    def view(self, payload: bytes, stride: int | None = None) -> int:
        """A buffer view over ``payload`` (4-byte aligned); its index."""
        self._align()
        view = {"buffer": 0, "byteOffset": len(self.data), "byteLength": len(payload)}
        if stride:
            view["byteStride"] = stride
        self.data += payload
        self.json["bufferViews"].append(view)
        return len(self.json["bufferViews"]) - 1

    def accessor(self, values: np.ndarray, *, normalized: bool = False, stride: int = 0,
                 type_name: str | None = None, minmax: bool = False) -> int:
        """An accessor over ``values`` ``(count, width)`` (its dtype stored as is); with a
        ``stride`` larger than an element, each element padded with 0xEE bytes."""
        values = np.ascontiguousarray(values)
        values = values.reshape(len(values), -1)
        element = values.shape[1] * values.itemsize
        rows = values.view(np.uint8).reshape(len(values), element)
        if stride:
            padded = np.full((len(values), stride), 0xEE, np.uint8)
            padded[:, :element] = rows
            rows = padded
        accessor = {"bufferView": self.view(rows.tobytes(), stride or None),
                    "componentType": COMPONENT[values.dtype.newbyteorder("=")],
                    "count": len(values), "type": type_name or TYPES[values.shape[1]]}
        if normalized:
            accessor["normalized"] = True
        if minmax:
            accessor["min"] = values.min(axis=0).tolist()
            accessor["max"] = values.max(axis=0).tolist()
        self.json["accessors"].append(accessor)
        return len(self.json["accessors"]) - 1

    def sparse(self, count: int, width: int, indices: np.ndarray, values: np.ndarray,
               base: np.ndarray | None = None) -> int:
        """A float accessor of ``count`` rows: ``base`` (zeros when None: no bufferView) with
        ``values`` at ``indices`` substituted."""
        accessor: dict[str, Any] = {"componentType": 5126, "count": count,
                                    "type": TYPES[width]}
        if base is not None:
            accessor["bufferView"] = self.view(np.asarray(base, "<f4").tobytes())
        accessor["sparse"] = {
            "count": len(indices),
            "indices": {"bufferView": self.view(np.asarray(indices, "<u2").tobytes()),
                        "componentType": 5123},
            "values": {"bufferView": self.view(np.asarray(values, "<f4").tobytes())}}
        self.json["accessors"].append(accessor)
        return len(self.json["accessors"]) - 1

    def add(self, key: str, item: dict[str, Any]) -> int:
        """Append ``item`` to the top-level array ``key``; its index."""
        self.json.setdefault(key, []).append(item)
        return len(self.json[key]) - 1

    def glb(self, path: Path) -> Path:
        """Write a ``.glb``: header, JSON chunk (space padded), BIN chunk (zero padded)."""
        self._align()
        gltf = dict(self.json, buffers=[{"byteLength": len(self.data)}])
        text = json.dumps(gltf).encode()
        text += b" " * (-len(text) % 4)
        body = struct.pack("<II", len(text), 0x4E4F534A) + text
        body += struct.pack("<II", len(self.data), 0x004E4942) + bytes(self.data)
        path.write_bytes(struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body)
        return path

    def gltf(self, path: Path, *, embed: bool = False) -> Path:
        """Write a ``.gltf`` with its buffer in ``<name>.bin`` beside it, or a data: URI."""
        uri = ("data:application/octet-stream;base64," + base64.b64encode(self.data).decode()
               if embed else path.with_suffix(".bin").name)
        if not embed:
            path.with_suffix(".bin").write_bytes(bytes(self.data))
        gltf = dict(self.json, buffers=[{"byteLength": len(self.data), "uri": uri}])
        path.write_text(json.dumps(gltf))
        return path


def triangle_scene(builder: Builder, *, normals: bool = True, mode: int | None = None,
                   indices: list[int] | None = None) -> int:
    """A mesh of a unit quad (4 vertices) on one node of the default scene; the node index."""
    positions = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    attributes = {"POSITION": builder.accessor(positions, minmax=True)}
    if normals:
        attributes["NORMAL"] = builder.accessor(np.tile([0, 0, 1], (4, 1)).astype(np.float32))
    primitive: dict[str, Any] = {"attributes": attributes}
    if indices is not None:
        primitive["indices"] = builder.accessor(np.array(indices, np.uint16))
    if mode is not None:
        primitive["mode"] = mode
    mesh = builder.add("meshes", {"name": "quad", "primitives": [primitive]})
    node = builder.add("nodes", {"name": "quad", "mesh": mesh})
    builder.json["scenes"] = [{"nodes": [node]}]
    builder.json["scene"] = 0
    return node
