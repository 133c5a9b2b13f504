"""Models, textures and materials: validation with clear errors, and upload to the GPU."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from sinewy.render.material import Material, Texture, TextureError
from sinewy.render.model import Model, ModelError
from sinewy.render.shader import mesh_shader


def test_cube_layout_and_buffers(gl) -> None:
    cube = Model.cube(2.0)
    assert cube.vertex_count == 24 and cube.indices is not None and len(cube.indices) == 36
    assert cube.layout == {"position": 3, "normal": 3, "uv": 2}
    assert np.abs(cube.vertices[:, :3]).max() == pytest.approx(1.0)
    # every face's normal points away from the centre and matches its winding (counter-clockwise)
    tri = cube.vertices[cube.indices.reshape(-1, 3), :3]
    face_normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert np.all(np.einsum("ij,ij->i", face_normal, cube.vertices[cube.indices[::3], 3:6]) > 0)
    vbo, ibo = cube.buffers(gl)
    assert vbo.size == 24 * 8 * 4 and ibo.size == 36 * 4
    fmt, names = cube.vertex_format(mesh_shader().program(gl))
    assert fmt == "3f 3f 2f" and names == ["in_position", "in_normal", "in_uv"]


def test_unused_attribute_is_skipped(gl) -> None:
    zeros = {"position": (3, 3), "tangent": (3, 4), "normal": (3, 3), "uv": (3, 2)}
    model = Model({name: np.zeros(shape) for name, shape in zeros.items()})
    fmt, names = model.vertex_format(mesh_shader().program(gl))
    assert fmt == "3f 16x 3f 2f" and "in_tangent" not in names


@pytest.mark.parametrize(
    ("attributes", "indices", "message"),
    [
        ({"normal": np.zeros((3, 3))}, None, "'position' is required"),
        ({"position": np.zeros((3, 5))}, None, r"shape \(3, 5\), expected \(V, 1..4\)"),
        ({"position": np.zeros((3, 3)), "uv": np.zeros((4, 2))}, None, "4 vertices, expected 3"),
        ({"position": np.full((3, 3), np.nan)}, None, "NaN"),
        ({"position": np.zeros((3, 3))}, np.array([0, 1, 3]), "index 2 is 3, expected 0..2"),
        ({"position": np.zeros((3, 3))}, np.array([0, 1]), "multiple of 3"),
        ({"position": np.zeros((3, 3))}, np.array([0.0, 1.0, 2.0]), "integer"),
    ],
)
def test_model_rejects_bad_data(attributes, indices, message) -> None:
    with pytest.raises(ModelError, match=message):
        Model(attributes, indices, name="m")


def test_texture_from_file_flips_for_gl(gl, tmp_path: Path) -> None:
    pixels = np.zeros((2, 3, 4), np.uint8)
    pixels[0] = (255, 0, 0, 255)  # top row red
    pixels[1] = (0, 0, 255, 128)  # bottom row blue, half transparent
    Image.fromarray(pixels).save(tmp_path / "t.png")
    texture = Texture.from_file(tmp_path / "t.png")
    assert texture.size == (3, 2)
    data = np.frombuffer(texture.texture(gl).read(), np.uint8).reshape(2, 3, 4)
    assert tuple(data[0, 0]) == (0, 0, 255, 128)  # GL row 0 (v = 0) is the image bottom
    assert tuple(data[1, 0]) == (255, 0, 0, 255)


def test_texture_errors(tmp_path: Path) -> None:
    with pytest.raises(TextureError, match=r"image .*missing\.png. not found; looked for"):
        Texture.from_file(tmp_path / "missing.png")
    (tmp_path / "junk.png").write_bytes(b"not an image at all")
    with pytest.raises(TextureError, match=r"junk\.png: not a readable image"):
        Texture.from_file(tmp_path / "junk.png")
    with pytest.raises(TextureError, match="expected"):
        Texture(np.zeros((4, 4, 2), np.uint8))
    with pytest.raises(TextureError, match="filter"):
        Texture(np.zeros((4, 4, 3), np.uint8), filter="cubic")


def test_material_color() -> None:
    assert Material(color=(1, 0.5, 0)).color == (1.0, 0.5, 0.0, 1.0)
    with pytest.raises(ValueError, match="3 or 4 components"):
        Material(color=(1, 2))


def test_sixteen_bit_grey_png_keeps_its_brightness(tmp_path: Path) -> None:
    # Pillow opens it as "I;16"; converting that to RGBA clips instead of scaling
    grey = np.array([[0, 257 * 64, 257 * 128, 65535]], np.uint16)
    Image.fromarray(grey).save(tmp_path / "grey16.png")
    texture = Texture.from_file(tmp_path / "grey16.png")
    assert texture.pixels[0, :, 0].tolist() == [0, 64, 128, 255]
    assert texture.pixels[0, :, 3].tolist() == [255] * 4


def test_material_texture_must_be_a_texture() -> None:
    with pytest.raises(TypeError, match=r"Material texture 'hero\.png': expected a Texture"):
        Material(texture="hero.png")
    with pytest.raises(ValueError, match="finite"):
        Material(color=(1, float("nan"), 0))
