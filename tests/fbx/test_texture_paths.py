"""Texture file names in an FBX are untrusted: only files inside the FBX's folder (or an
explicit texture folder) are read, as bounded regular files, and the warnings and metadata name
them relative to the source (no absolute machine path, no hint of which outside files exist)."""

from __future__ import annotations

import io
import os
from pathlib import Path

import crafted_images
import pytest
from fbx_ascii import HEADER
from PIL import Image
from sinewy.core.assets import load_asset
from sinewy.fbx import images
from sinewy.fbx.cli import main
from sinewy.fbx.convert import convert_file


def png(colour: tuple[int, int, int] = (200, 10, 10)) -> bytes:
    out = io.BytesIO()
    Image.new("RGB", (4, 4), colour).save(out, format="PNG")
    return out.getvalue()


def textured_fbx(path: Path, filename: str, relative: str) -> Path:
    """A one-triangle FBX whose material's diffuse colour is a texture file named as given."""
    def quoted(text: str) -> str:
        return text.replace('"', "&quot;")

    objects = (
        '\tModel: 100, "Model::shape", "Mesh" {\n\t\tVersion: 232\n\t}\n'
        '\tGeometry: 200, "Geometry::", "Mesh" {\n\t\tVertices: *9 {\n\t\t\ta: '
        '0,0,0,1,0,0,0,1,0\n\t\t}\n\t\tPolygonVertexIndex: *3 {\n\t\t\ta: 0,1,-3\n\t\t}\n'
        '\t\tGeometryVersion: 124\n\t}\n'
        '\tMaterial: 300, "Material::paint", "" {\n\t\tShadingModel: "phong"\n\t}\n'
        f'\tTexture: 400, "Texture::tex", "" {{\n\t\tFileName: "{quoted(filename)}"\n'
        f'\t\tRelativeFilename: "{quoted(relative)}"\n\t}}\n'
    )
    links = ('\tC: "OO",100,0\n\tC: "OO",200,100\n\tC: "OO",300,100\n'
             '\tC: "OP",400,300, "DiffuseColor"\n')
    path.write_text(f"{HEADER}Objects:  {{\n{objects}}}\nConnections:  {{\n{links}}}\n")
    return path


@pytest.fixture
def layout(tmp_path: Path) -> Path:
    (tmp_path / "pack").mkdir()
    (tmp_path / "private").mkdir()
    (tmp_path / "private" / "photo.png").write_bytes(png((1, 2, 3)))
    return tmp_path


def _convert(fbx: Path, out: Path, **options):
    report = convert_file(fbx, out, **options)
    return load_asset(out), report


@pytest.mark.parametrize("relative, filename", [
    ("../private/photo.png", "../private/photo.png"),
    ("..\\private\\photo.png", "..\\private\\photo.png"),
    ("", "{root}/private/photo.png"),
    ("{root}/private/photo.png", "{root}/private/photo.png"),
])
def test_a_texture_outside_the_folder_is_never_read(layout: Path, relative: str,
                                                    filename: str) -> None:
    root = str(layout)
    fbx = textured_fbx(layout / "pack" / "m.fbx", filename.format(root=root),
                       relative.format(root=root))
    asset, report = _convert(fbx, layout / "m.snw")
    assert asset.images == [] and asset.materials[0].base_color_texture == -1
    (warning,) = [w for w in report["warnings"] if "texture" in w]
    assert root not in warning and root not in str(asset.metadata)  # no machine paths


def test_the_same_names_inside_the_folder_are_read(layout: Path) -> None:
    (layout / "pack" / "photo.png").write_bytes(png())
    fbx = textured_fbx(layout / "pack" / "m.fbx", f"{layout}/private/photo.png",
                       "../private/photo.png")
    asset, report = _convert(fbx, layout / "m.snw")
    (image,) = asset.images  # the bare name beside the FBX, not the file outside
    assert bytes(image.data) == png()
    assert [w for w in report["warnings"] if "texture" in w] == []


def test_a_texture_folder_given_explicitly_is_searched(layout: Path) -> None:
    fbx = textured_fbx(layout / "pack" / "m.fbx", "photo.png", "photo.png")
    asset, _ = _convert(fbx, layout / "m.snw", texture_dir=layout / "private")
    (image,) = asset.images
    assert bytes(image.data) == png((1, 2, 3))


def test_the_command_line_takes_a_texture_folder(layout: Path) -> None:
    fbx = textured_fbx(layout / "pack" / "m.fbx", "photo.png", "photo.png")
    out = layout / "cli.snw"
    assert main(["convert", str(fbx), "-o", str(out), "--texture-dir",
                 str(layout / "private")]) == 0
    asset = load_asset(out)
    assert bytes(asset.images[0].data) == png((1, 2, 3))
    assert asset.metadata["options"]["texture_dir"] == "../private"  # relative to the source


def test_warnings_say_where_relative_to_the_source(layout: Path) -> None:
    fbx = textured_fbx(layout / "pack" / "m.fbx", "textures/none.png", "textures\\none.png")
    _, report = _convert(fbx, layout / "m.snw")
    (warning,) = [w for w in report["warnings"] if "texture" in w]
    assert "not found" in warning and "'textures/none.png'" in warning
    assert str(layout) not in warning


def test_a_huge_or_special_texture_is_refused_before_reading(layout: Path,
                                                            monkeypatch) -> None:
    with open(layout / "pack" / "big.png", "wb") as file:
        file.truncate(images.MAX_BYTES + 1)  # sparse: reading it would cost its size
    os.mkfifo(layout / "pack" / "pipe.png")
    for name in ("big.png", "pipe.png"):
        fbx = textured_fbx(layout / "pack" / "m.fbx", name, name)
        asset, report = _convert(fbx, layout / f"{name}.snw")
        (warning,) = [w for w in report["warnings"] if "texture" in w]
        assert asset.images == []
        assert ("more than" in warning) if name == "big.png" else ("not a regular" in warning)


def test_a_texture_over_the_pixel_budget_is_refused_from_its_header(layout: Path) -> None:
    side = 8192  # side x (side + 1): one row over MAX_IMAGE_PIXELS, a small file
    (layout / "pack" / "bomb.png").write_bytes(crafted_images.png(side, side + 1))
    fbx = textured_fbx(layout / "pack" / "m.fbx", "bomb.png", "bomb.png")
    asset, report = _convert(fbx, layout / "bomb.snw")
    (warning,) = [w for w in report["warnings"] if "texture" in w]
    assert asset.images == [] and f"{side}x{side + 1} pixels, more than" in warning
