"""Materials of the meshes' slots: base colour, emissive, metallic, roughness and the base
colour texture, whose image is embedded in the FBX or a file inside its folder (or the texture
folders given)."""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path, PureWindowsPath
from typing import Any

import numpy as np
from sinewy.core.assets import ImageData, MaterialData
from sinewy.offline.images import image_data

from .. import images
from .binding import items, pin


class MaterialTable:
    """The asset's materials and images, each made once (materials by ufbx element, images by
    their bytes), in first-use order."""

    def __init__(self, fbx: Path, warnings: list[str], texture_dirs: Sequence[str] = ()) -> None:
        self.folders = [fbx.parent, *map(Path, texture_dirs)]
        self.warnings = warnings
        self.materials: list[MaterialData] = []
        self.images: list[ImageData] = []
        self._material_rows: dict[int, int] = {}
        self._image_rows: dict[str, int] = {}

    def slots(self, materials: list[Any]) -> np.ndarray:
        """``Mesh.material_ids`` for a mesh's ufbx slot materials (-1 for a mesh with none)."""
        if not materials:
            return np.full(1, -1, np.int32)
        return np.array([self._material(m) for m in materials], np.int32)

    def _material(self, material: Any) -> int:
        row = self._material_rows.get(material.element_id)
        if row is None:
            row = self._material_rows[material.element_id] = len(self.materials)
            self.materials.append(self._read(material))
        return row

    def _read(self, material: Any) -> MaterialData:
        pbr = pin(material.pbr)
        base = _vector(pbr.base_color, 3, 1.0) * _value(pbr.base_factor, 1.0)
        emissive = _vector(pbr.emission_color, 3, 0.0) * _value(pbr.emission_factor, 1.0)
        opacity = _value(pbr.opacity, 1.0)
        texture = pin(pin(pbr.base_color).texture)
        return MaterialData(
            name=material.name,
            base_color=np.array([*base, opacity], np.float32),
            emissive=emissive.astype(np.float32),
            metallic=_value(pbr.metalness, 0.0),
            roughness=_value(pbr.roughness, 1.0),  # none given: matte, as a Lambert surface
            base_color_texture=-1 if texture is None else self._texture(material.name, texture),
        )

    def _texture(self, material: str, texture: Any) -> int:
        """The image row of a texture, or -1 (with a warning naming it) when its file is
        missing or not an image: the material then shows its base colour."""
        files = items(texture.file_textures) or [texture]
        texture = files[0]
        label = texture.relative_filename or texture.filename or texture.name
        if images.absolute_name(label):
            label = PureWindowsPath(label).name  # an absolute name: the author's machine
        name = PureWindowsPath(label).name or texture.name
        data = bytes(texture.content)
        where = "embedded"
        if not data:
            names = images.texture_names(texture.relative_filename, texture.filename,
                                         texture.absolute_filename)
            found = images.read_texture(self.folders, names)
            if isinstance(found, str):
                self.warnings.append(f"material {material!r}: base colour texture {label!r} "
                                     f"{found}; using the base colour")
                return -1
            data, where = found
        key = hashlib.sha256(data).hexdigest()
        if key not in self._image_rows:
            try:
                image = image_data(name, data)
            except ValueError as error:
                self.warnings.append(f"material {material!r}: base colour texture {label!r} "
                                     f"({where}): {error}; using the base colour")
                return -1
            self._image_rows[key] = len(self.images)
            self.images.append(image)
        return self._image_rows[key]


def _value(material_map: Any, default: float) -> float:
    material_map = pin(material_map)
    if not material_map.has_value:
        return default
    value = float(material_map.value_vec4[0])
    return value if np.isfinite(value) else default


def _vector(material_map: Any, size: int, default: float) -> np.ndarray:
    material_map = pin(material_map)
    if not material_map.has_value:
        return np.full(size, default)
    value = np.array(tuple(material_map.value_vec4)[:size], np.float64)
    return np.where(np.isfinite(value), value, default)
