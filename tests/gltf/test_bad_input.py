"""Bad glTF input (the issue's list): each case is one line naming the file and the field, a
``GltfError``, and nothing written."""

from __future__ import annotations

import io
import struct
import zlib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from gltf_build import Builder, triangle_scene
from PIL import Image
from sinewy.gltf import GltfError, convert_file


def _png(width: int, height: int) -> bytes:
    """A PNG whose header claims ``width`` x ``height`` over a tiny compressed body."""
    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(
            ">I", zlib.crc32(kind + body))
    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) +
            chunk(b"IDAT", zlib.compress(b"\0" * 1024)) + chunk(b"IEND", b""))


def _textured(b: Builder, image: dict) -> None:
    triangle_scene(b, indices=[0, 1, 2])
    b.json["images"] = [image]
    b.json["textures"] = [{"source": 0}]
    b.json["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
    b.json["meshes"][0]["primitives"][0]["material"] = 0


def _glb(tmp_path: Path, edit: Callable[[Builder], None] | None = None) -> Path:
    b = Builder()
    triangle_scene(b, indices=[0, 1, 2, 0, 2, 3])
    if edit:
        edit(b)
    return b.glb(tmp_path / "bad.glb")


def _times_with(value: float) -> Callable[[Builder], None]:
    def edit(b: Builder) -> None:
        times = b.accessor(np.array([0.0, value], np.float32))
        output = b.accessor(np.zeros((2, 3), np.float32))
        b.add("animations", {"samplers": [{"input": times, "output": output}],
                             "channels": [{"sampler": 0,
                                           "target": {"node": 0, "path": "translation"}}]})
    return edit


def _set(path: str, value: object) -> Callable[[Builder], None]:
    def edit(b: Builder) -> None:
        *parents, last = path.split(".")
        where = b.json
        for key in parents:
            where = where[int(key)] if key.isdigit() else where[key]
        where[int(last) if last.isdigit() else last] = value
    return edit


def _bytes_edit(change: Callable[[bytes], bytes]) -> Callable[[Path], Path]:
    def apply(path: Path) -> Path:
        path.write_bytes(change(path.read_bytes()))
        return path
    return apply


def _image(tmp_path: Path, image: dict, extra: dict[str, bytes] | None = None) -> Path:
    b = Builder()
    _textured(b, image)
    for name, data in (extra or {}).items():
        (tmp_path / name).write_bytes(data)
    return b.gltf(tmp_path / "bad.gltf")


CASES = {
    "truncated chunk": (lambda p: _bytes_edit(lambda d: d[:-7])(_glb(p)), "GLB header length"),
    "chunk length": (lambda p: _bytes_edit(
        lambda d: d[:12] + struct.pack("<I", 1 << 30) + d[16:])(_glb(p)), "GLB chunk 0"),
    "accessor past view": (lambda p: _glb(p, _set("accessors.0.count", 99)),
                           "accessors[0].bufferView"),
    "index past vertices": (lambda p: _glb(p, lambda b: b.json["accessors"][2].update(
        bufferView=b.view(np.array([0, 1, 9], "<u2").tobytes()), count=3)),
        "meshes[0].primitives[0].indices"),
    "NaN key": (lambda p: _glb(p, _times_with(float("nan"))), "accessors[3]"),
    "NaN matrix": (lambda p: _glb(p, _set("nodes.0.matrix", [float("nan")] + [0.0] * 15)),
                   "nodes[0].matrix[0]"),
    "uri climbs out": (lambda p: _image(p, {"uri": "../../secret.png"}), "images[0].uri"),
    "uri escaped climb": (lambda p: _image(p, {"uri": "%2E%2E/%2E%2E/secret.png"}),
                          "images[0].uri"),
    "absolute uri": (lambda p: _image(p, {"uri": "/etc/passwd"}), "images[0].uri"),
    "file url": (lambda p: _image(p, {"uri": "file:///etc/passwd"}), "images[0].uri"),
    "symlink out": (lambda p: _image(p, {"uri": "link.png"}, {}) if (
        p / "link.png").symlink_to("/etc/hostname") is None else None, "images[0].uri"),
    "image does not decode": (lambda p: _image(p, {"uri": "x.png"}, {"x.png": b"not a png"}),
                              "images[0]"),
    "PNG bomb": (lambda p: _image(p, {"uri": "bomb.png"}, {"bomb.png": _png(60000, 60000)}),
                 "images[0]"),
    "needed extension": (lambda p: _glb(p, _set("extensionsRequired",
                                                ["EXT_meshopt_compression"])),
                         "EXT_meshopt_compression"),
    "basisu": (lambda p: _glb(p, _set("extensionsRequired", ["KHR_texture_basisu"])),
               "KHR_texture_basisu"),
    "zeros bomb": (lambda p: _glb(p, lambda b: b.json["accessors"].append(
        {"componentType": 5126, "count": 2_000_000_000, "type": "MAT4"}) or b.json[
        "meshes"][0]["primitives"][0]["attributes"].update(TEXCOORD_1=3)), "accessors[3].count"),
    "endless clip": (lambda p: _glb(p, _times_with(1e30)), "animations[0]"),
    "deep JSON": (lambda p: (p / "deep.gltf").write_text("[" * 200_000) and p / "deep.gltf",
                  "JSON"),
    "node cycle": (lambda p: _glb(p, _set("nodes.0.children", [0])), "nodes[0].children"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_line_and_writes_nothing(tmp_path: Path, case: str) -> None:
    make, field = CASES[case]
    source = make(tmp_path)
    out = tmp_path / "out" / "bad.snw"
    with pytest.raises(GltfError) as caught:
        convert_file(source, out)
    message = str(caught.value)
    assert "\n" not in message
    assert str(source) in message and field in message, message
    assert not out.exists() and not out.parent.exists()


def test_the_bomb_png_is_what_it_claims() -> None:
    # The crafted file is a PNG header Pillow reads as 60000 x 60000 (its sanity).
    with pytest.raises(Image.DecompressionBombError):
        Image.open(io.BytesIO(_png(60000, 60000)))


def test_a_good_image_beside_the_file_is_read(tmp_path: Path) -> None:
    from sinewy.gltf.extraction import read_scene

    picture = io.BytesIO()
    Image.new("RGB", (4, 2), (255, 0, 0)).save(picture, format="PNG")
    (tmp_path / "sub dir").mkdir()
    (tmp_path / "sub dir" / "red.png").write_bytes(picture.getvalue())
    raw = read_scene(_image(tmp_path, {"uri": "sub%20dir/red.png"}))  # percent-escaped
    assert (raw.images[0].width, raw.images[0].height) == (4, 2)
    assert raw.materials[0].base_color_texture == 0
