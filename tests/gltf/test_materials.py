"""glTF materials through conversion and format 4: every MaterialData field written and read
back, KHR_texture_transform checked against the spec's formula applied to sample points (in
glTF's texture space, then flipped into the engine's), emissive strength multiplied in, and a
material record with a bad field refused on loading."""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pytest
from gltf_build import Builder, triangle_scene
from PIL import Image
from sinewy.core.assets import AssetFormatError, load_asset, read_sections
from sinewy.core.assets.layout import MATERIAL_RECORD, Kind
from sinewy.core.assets.model import ALPHA_MASK, TEXTURE_SLOTS
from sinewy.gltf import convert_file

OFFSET, ROTATION, SCALE = (0.25, -0.5), 0.6, (2.0, 0.5)


def _png(colour: tuple[int, int, int]) -> bytes:
    out = io.BytesIO()
    Image.new("RGB", (2, 2), colour).save(out, format="PNG")
    return out.getvalue()


@pytest.fixture(scope="module")
def converted(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    b = Builder()
    triangle_scene(b, indices=[0, 1, 2])
    b.json["images"] = [{"bufferView": b.view(_png((255, 0, 0))), "mimeType": "image/png"},
                        {"bufferView": b.view(_png((0, 0, 255))), "mimeType": "image/png"}]
    b.json["textures"] = [{"source": 0}, {"source": 1}]
    transform = {"KHR_texture_transform": {"offset": list(OFFSET), "rotation": ROTATION,
                                           "scale": list(SCALE), "texCoord": 1}}
    b.json["materials"] = [{
        "name": "full",
        "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 1.0, 0.75],
                                 "baseColorTexture": {"index": 0, "extensions": transform},
                                 "metallicFactor": 0.3, "roughnessFactor": 0.6,
                                 "metallicRoughnessTexture": {"index": 1}},
        "normalTexture": {"index": 1, "scale": 0.8, "texCoord": 1},
        "occlusionTexture": {"index": 0, "strength": 0.4},
        "emissiveTexture": {"index": 1}, "emissiveFactor": [1.0, 0.5, 0.0],
        "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 3.0}},
        "alphaMode": "MASK", "alphaCutoff": 0.3, "doubleSided": True}]
    b.json["extensionsUsed"] = ["KHR_texture_transform", "KHR_materials_emissive_strength"]
    b.json["meshes"][0]["primitives"][0]["material"] = 0
    folder = tmp_path_factory.mktemp("materials")
    out = folder / "full.snw"
    convert_file(b.glb(folder / "full.glb"), out)
    return out, folder


def test_every_field_round_trips(converted: tuple[Path, Path]) -> None:
    asset = load_asset(converted[0])
    (material,) = asset.materials
    assert len(asset.images) == 2
    np.testing.assert_allclose(material.base_color, [0.5, 0.25, 1.0, 0.75])
    np.testing.assert_allclose(material.emissive, [3.0, 1.5, 0.0])  # strength multiplied in
    assert math.isclose(material.metallic, 0.3, rel_tol=1e-6)
    assert math.isclose(material.roughness, 0.6, rel_tol=1e-6)
    textures = [getattr(material, f"{slot}_texture") for slot in TEXTURE_SLOTS]
    assert textures == [0, 1, 1, 0, 1]
    assert math.isclose(material.normal_scale, 0.8, rel_tol=1e-6)
    assert math.isclose(material.occlusion_strength, 0.4, rel_tol=1e-6)
    assert material.alpha_mode == ALPHA_MASK
    assert math.isclose(material.alpha_cutoff, 0.3, rel_tol=1e-6)
    assert material.double_sided is True
    assert list(material.uv_sets) == [1, 0, 1, 0, 0]  # the transform's texCoord overrides


def test_texture_transform_in_engine_space(converted: tuple[Path, Path]) -> None:
    matrix = np.asarray(load_asset(converted[0]).materials[0].uv_transforms[0], np.float64)
    rng = np.random.default_rng(2)
    for u, v in rng.random((10, 2)):
        # The spec (KHR_texture_transform): scale, then rotate, then offset, in glTF's space
        # (v down); the engine's v runs up: v_gltf = 1 - v_engine.
        x, y = u * SCALE[0], (1 - v) * SCALE[1]
        c, s = math.cos(ROTATION), math.sin(ROTATION)
        x, y = c * x + s * y + OFFSET[0], -s * x + c * y + OFFSET[1]
        ours = matrix @ [u, v, 1.0]
        np.testing.assert_allclose(ours, [x, 1 - y], atol=1e-6)
    others = np.asarray(load_asset(converted[0]).materials[0].uv_transforms[1:])
    np.testing.assert_allclose(others, np.tile(np.eye(3)[:2], (4, 1, 1)), atol=1e-7)


@pytest.mark.parametrize(("field", "value"), [("alpha_mode", 7), ("normal_texture", 9),
                                              ("reserved", 1), ("uv_sets", 2)])
def test_bad_material_record_is_refused(converted: tuple[Path, Path], field: str,
                                        value: int) -> None:
    path, folder = converted
    section = next(s for s in read_sections(path) if s.kind == Kind.MATERIALS)
    data = bytearray(path.read_bytes())
    at = section.offset + MATERIAL_RECORD.fields[field][1]
    data[at:at + 1] = bytes([value])
    bad = folder / f"bad-{field}.snw"
    bad.write_bytes(bytes(data))
    with pytest.raises(AssetFormatError, match=field):
        load_asset(bad, verify=False)
