"""glTF materials to ``MaterialData`` (metallic-roughness, alpha mode, double-sided, each
texture's UV set and KHR_texture_transform, KHR_materials_emissive_strength) and their images
(bytes from a buffer view, a file beside the glTF or a ``data:`` URI, checked by decoding)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from sinewy.core.assets import ImageData, MaterialData
from sinewy.core.assets.model import ALPHA_BLEND, ALPHA_MASK, ALPHA_OPAQUE, TEXTURE_SLOTS
from sinewy.offline import images

from .document import Document

_ALPHA = {"OPAQUE": ALPHA_OPAQUE, "MASK": ALPHA_MASK, "BLEND": ALPHA_BLEND}
#: glTF's texture space (origin top left) to the engine's (bottom left) and back: v -> 1 - v.
_FLIP_V = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 1.0], [0.0, 0.0, 1.0]])


def uv_transform(doc: Document, info: dict[str, Any], field: str) -> tuple[int, np.ndarray]:
    """``(texCoord, 2x3 matrix)`` of a textureInfo in engine texture space: KHR_texture_transform
    (offset, rotation, scale; its texCoord overrides) conjugated by the v flip."""
    tex_coord = doc.integer(info.get("texCoord", 0), f"{field}.texCoord", high=1)
    extension = (info.get("extensions") or {}).get("KHR_texture_transform")
    matrix = np.eye(3)
    if isinstance(extension, dict):
        where = f"{field}.extensions.KHR_texture_transform"
        offset = doc.vector(extension.get("offset", [0.0, 0.0]), 2, f"{where}.offset")
        scale = doc.vector(extension.get("scale", [1.0, 1.0]), 2, f"{where}.scale")
        angle = doc.number(extension.get("rotation", 0.0), f"{where}.rotation")
        cos, sin = math.cos(angle), math.sin(angle)
        translation = np.array([[1, 0, offset[0]], [0, 1, offset[1]], [0, 0, 1]])
        rotation = np.array([[cos, sin, 0], [-sin, cos, 0], [0, 0, 1]])
        matrix = translation @ rotation @ np.diag([scale[0], scale[1], 1.0])
        if "texCoord" in extension:
            tex_coord = doc.integer(extension["texCoord"], f"{where}.texCoord", high=1)
    return tex_coord, (_FLIP_V @ matrix @ _FLIP_V)[:2].astype(np.float32)


class MaterialTable:
    """The asset's materials (one per glTF material used) and images (one per glTF image
    used), in first-use order."""

    def __init__(self, doc: Document, warnings: list[str]) -> None:
        self.doc, self.warnings = doc, warnings
        self.materials: list[MaterialData] = []
        self.images: list[ImageData] = []
        self._rows: dict[int, int] = {}
        self._image_rows: dict[int, int] = {}

    def slots(self, materials: list[int]) -> np.ndarray:
        """``Mesh.material_ids`` for the glTF materials of a mesh's slots (-1: none)."""
        return np.array([self.material(m) if m >= 0 else -1 for m in materials], np.int32)

    def material(self, index: int) -> int:
        """The asset row of glTF material ``index`` (read on first use)."""
        if index not in self._rows:
            self._rows[index] = len(self.materials)
            self.materials.append(self._read(index))
        return self._rows[index]

    def _read(self, index: int) -> MaterialData:
        doc = self.doc
        source = doc.item("materials", index, "material")
        where = f"materials[{index}]"
        pbr = source.get("pbrMetallicRoughness") or {}
        if not isinstance(pbr, dict):
            raise doc.fail(f"{where}.pbrMetallicRoughness", "expected an object")
        extensions = source.get("extensions") or {}
        strength = (extensions.get("KHR_materials_emissive_strength") or {}).get(
            "emissiveStrength", 1.0)
        strength = doc.number(strength, f"{where}.extensions.KHR_materials_emissive_strength",
                              low=0.0)
        for name in extensions:
            if name not in ("KHR_materials_emissive_strength",):
                self.warnings.append(f"{where}: extension {name} is not read (skipped)")
        alpha = source.get("alphaMode", "OPAQUE")
        if alpha not in _ALPHA:
            raise doc.fail(f"{where}.alphaMode", f"{alpha!r}: expected OPAQUE, MASK or BLEND")
        material = MaterialData(
            name=str(source.get("name") or f"material{index}"),
            base_color=doc.vector(pbr.get("baseColorFactor", [1.0] * 4), 4,
                                  f"{where}.pbrMetallicRoughness.baseColorFactor"
                                  ).astype(np.float32),
            emissive=(doc.vector(source.get("emissiveFactor", [0.0] * 3), 3,
                                 f"{where}.emissiveFactor") * strength).astype(np.float32),
            metallic=doc.number(pbr.get("metallicFactor", 1.0),
                                f"{where}.pbrMetallicRoughness.metallicFactor", low=0, high=1),
            roughness=doc.number(pbr.get("roughnessFactor", 1.0),
                                 f"{where}.pbrMetallicRoughness.roughnessFactor", low=0, high=1),
            alpha_mode=_ALPHA[alpha],
            alpha_cutoff=doc.number(source.get("alphaCutoff", 0.5), f"{where}.alphaCutoff",
                                    low=0.0),
            double_sided=source.get("doubleSided", False) is True,
        )
        infos = {"base_color": (pbr, "baseColorTexture"),
                 "metallic_roughness": (pbr, "metallicRoughnessTexture"),
                 "normal": (source, "normalTexture"), "occlusion": (source, "occlusionTexture"),
                 "emissive": (source, "emissiveTexture")}
        for slot, (parent, key) in infos.items():
            info = parent.get(key)
            if info is None:
                continue
            field = f"{where}.{'pbrMetallicRoughness.' if parent is pbr else ''}{key}"
            if not isinstance(info, dict):
                raise doc.fail(field, "expected an object")
            row = TEXTURE_SLOTS.index(slot)
            image = self._texture(info.get("index"), f"{field}.index")
            setattr(material, f"{slot}_texture", image)
            material.uv_sets[row], material.uv_transforms[row] = uv_transform(doc, info, field)
            if slot == "normal":
                material.normal_scale = doc.number(info.get("scale", 1.0), f"{field}.scale")
            if slot == "occlusion":
                material.occlusion_strength = doc.number(info.get("strength", 1.0),
                                                         f"{field}.strength", low=0, high=1)
        return material

    def _texture(self, index: Any, field: str) -> int:
        """The asset image row of glTF texture ``index``."""
        texture = self.doc.item("textures", index, field)
        source = texture.get("source")
        if source is None:
            names = sorted((texture.get("extensions") or {}).keys())
            raise self.doc.fail(f"textures[{index}].source", f"missing (the image is in "
                                f"extension {', '.join(names) or 'none'}, not read)")
        self.doc.item("images", source, f"textures[{index}].source")
        if source not in self._image_rows:
            self._image_rows[source] = len(self.images)
            self.images.append(self._image(source))
        return self._image_rows[source]

    def _image(self, index: Any) -> ImageData:
        doc = self.doc
        image = doc.item("images", index, "texture.source")
        where = f"images[{index}]"
        if "bufferView" in image:
            data = doc.view_bytes(image["bufferView"], f"{where}.bufferView")
        else:
            data = doc.uri_bytes(image.get("uri"), f"{where}.uri")
        name = str(image.get("name") or image.get("uri", "")[:64] or f"image{index}")
        try:
            return images.image_data(name, data)
        except ValueError as error:
            raise doc.fail(where, str(error)) from None
