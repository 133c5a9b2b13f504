"""Physically based materials: glTF 2.0's metallic-roughness model, drawn by ``pbr.frag``.

A ``PbrMaterial`` holds linear factors and optional textures as glTF does (base colour and
emissive images are sRGB-encoded, decoded in the shader; metallic-roughness, normal and
occlusion images are linear). ``GraphicsObject`` and ``Submesh`` draw one with the PBR
shaders unless given another shader; lights come from the light components (``lights.py``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import moderngl
import numpy as np
from sinewy.render.material import WHITE, Texture
from sinewy.render.shader import Shader

if TYPE_CHECKING:
    from sinewy.core.assets import MaterialData

ALPHA_MODES = ("opaque", "mask", "blend")  # index = MaterialData.alpha_mode (glTF alphaMode)
#: Texture units of the PBR shader's samplers, in ``MaterialData``'s TEXTURE_SLOTS order.
TEXTURE_UNITS = {"u_base_color_texture": 0, "u_metallic_roughness_texture": 1,
                 "u_normal_texture": 2, "u_occlusion_texture": 3, "u_emissive_texture": 4}
FLAT_NORMAL = Texture.solid((128, 128, 255, 255))  # bound where a material has no normal map


def pbr_mesh_shader() -> Shader:
    """The PBR shader of ``GraphicsObject`` models (``mesh.vert`` + ``pbr.frag``)."""
    return Shader("mesh.vert", "pbr.frag")


def pbr_submesh_shader() -> Shader:
    """The PBR shader of submeshes (``submesh.vert`` + ``pbr.frag``)."""
    return Shader("submesh.vert", "pbr.frag")


PBR_MESH_SHADER = pbr_mesh_shader()
PBR_SUBMESH_SHADER = pbr_submesh_shader()
#: The shadow pass's shaders: the same vertex stages, depth only.
DEPTH_MESH_SHADER = Shader("mesh.vert", "depth.frag")
DEPTH_SUBMESH_SHADER = Shader("submesh.vert", "depth.frag")


def casts_shadow(material: object) -> bool:
    """True for a material whose objects cast shadows: an opaque or masked ``PbrMaterial``."""
    return isinstance(material, PbrMaterial) and not material.blended


@dataclass(eq=False)
class PbrMaterial:
    """A glTF metallic-roughness surface. Factors multiply their textures: ``base_color``
    (linear RGBA) times ``base_color_texture`` (sRGB), ``metallic`` and ``roughness`` times
    the B and G channels of ``metallic_roughness_texture``, ``emissive`` (linear RGB, may
    exceed 1) times ``emissive_texture`` (sRGB). ``normal_texture`` is a tangent-space normal
    map (its xy scaled by ``normal_scale``), ``occlusion_texture``'s R darkens the ambient
    light by ``occlusion_strength``. ``alpha_mode`` is ``"opaque"``, ``"mask"`` (fragments
    with alpha below ``alpha_cutoff`` are dropped) or ``"blend"`` (drawn after the opaque
    objects, back to front); a ``double_sided`` surface is lit on both faces, another has its
    back faces culled. ``uv_transforms`` (5, 2, 3), one per texture in ``TEXTURE_UNITS``
    order, map the vertex uv to the texture's (``uv' = M @ (u, v, 1)``, glTF's
    KHR_texture_transform; identity by default). ``uniforms`` are extra values for a custom
    shader."""

    base_color: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    metallic: float = 0.0
    roughness: float = 1.0
    emissive: tuple[float, float, float] = (0.0, 0.0, 0.0)
    base_color_texture: Texture | None = None
    metallic_roughness_texture: Texture | None = None
    normal_texture: Texture | None = None
    normal_scale: float = 1.0
    occlusion_texture: Texture | None = None
    occlusion_strength: float = 1.0
    emissive_texture: Texture | None = None
    alpha_mode: str = "opaque"
    alpha_cutoff: float = 0.5
    double_sided: bool = False
    uv_transforms: np.ndarray = field(default_factory=lambda: np.tile(
        np.eye(3, dtype=np.float32)[:2], (len(TEXTURE_UNITS), 1, 1)))
    uniforms: dict[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        color = tuple(float(c) for c in self.base_color)
        color = (*color, 1.0) if len(color) == 3 else color
        if len(color) != 4 or not all(np.isfinite(color)) or min(color) < 0:
            raise ValueError(f"PbrMaterial base_color {self.base_color!r}: expected 3 or 4 "
                             "finite components >= 0")
        self.base_color = color
        emissive = tuple(float(c) for c in self.emissive)
        if len(emissive) != 3 or not all(np.isfinite(emissive)) or min(emissive) < 0:
            raise ValueError(f"PbrMaterial emissive {self.emissive!r}: expected 3 finite "
                             "components >= 0")
        self.emissive = emissive
        for name, low, high in (("metallic", 0, 1), ("roughness", 0, 1), ("alpha_cutoff", 0, 1),
                                ("occlusion_strength", 0, 1), ("normal_scale", -16, 16)):
            value = float(getattr(self, name))
            if not low <= value <= high:  # also refuses NaN
                raise ValueError(f"PbrMaterial {name} {getattr(self, name)!r}: expected "
                                 f"{low}..{high}")
            setattr(self, name, value)
        if self.alpha_mode not in ALPHA_MODES:
            raise ValueError(f"PbrMaterial alpha_mode {self.alpha_mode!r}: expected one of "
                             f"{ALPHA_MODES}")
        for name in TEXTURE_UNITS:
            value = getattr(self, name[2:])
            if value is not None and not isinstance(value, Texture):
                raise TypeError(f"PbrMaterial {name[2:]} {value!r}: expected a Texture or None")
        self.double_sided = bool(self.double_sided)
        transforms = np.asarray(self.uv_transforms, np.float32)
        if transforms.shape != (len(TEXTURE_UNITS), 2, 3) or not np.isfinite(transforms).all():
            raise ValueError(f"PbrMaterial uv_transforms of shape {transforms.shape}: expected "
                             f"({len(TEXTURE_UNITS)}, 2, 3) finite numbers")
        self.uv_transforms = transforms

    @property
    def blended(self) -> bool:
        """True for ``alpha_mode="blend"``: drawn after the opaque objects, back to front."""
        return self.alpha_mode == "blend"

    def textures(self) -> list[Texture]:
        """The textures this material samples (for freeing them when no longer drawn)."""
        return [t for t in (getattr(self, name[2:]) for name in TEXTURE_UNITS) if t is not None]

    @classmethod
    def from_data(cls, data: MaterialData, images: list[Texture | None]) -> PbrMaterial:
        """The material of an asset's ``MaterialData``; ``images`` are the asset's decoded
        images (None where one did not decode: that texture is left out). Every texture is
        sampled with the first UV set (the drawn vertex stream has one), through its
        ``uv_transforms``."""

        def image(index: int) -> Texture | None:
            return images[index] if 0 <= index < len(images) else None

        mode = int(data.alpha_mode)
        return cls(
            tuple(np.clip(np.asarray(data.base_color, np.float64), 0.0, None)),
            float(np.clip(data.metallic, 0.0, 1.0)), float(np.clip(data.roughness, 0.0, 1.0)),
            tuple(np.clip(np.asarray(data.emissive, np.float64), 0.0, None)),
            image(data.base_color_texture), image(data.metallic_roughness_texture),
            image(data.normal_texture), float(np.clip(data.normal_scale, -16, 16)),
            image(data.occlusion_texture), float(np.clip(data.occlusion_strength, 0.0, 1.0)),
            image(data.emissive_texture), ALPHA_MODES[mode if 0 <= mode < 3 else 0],
            float(np.clip(data.alpha_cutoff, 0.0, 1.0)), bool(data.double_sided),
            np.array(data.uv_transforms, np.float32))

    def bind(self, ctx: moderngl.Context, program: moderngl.Program) -> None:
        """Set the factors and bind the textures (units ``TEXTURE_UNITS``) that ``program``
        declares; a missing texture is white (with no normal map the normal is kept)."""
        for name, value in (
            ("u_base_color", self.base_color), ("u_metallic", self.metallic),
            ("u_roughness", self.roughness), ("u_emissive", self.emissive),
            ("u_normal_scale", self.normal_scale),
            ("u_texture_mask", sum(1 << unit for name, unit in TEXTURE_UNITS.items()
                                   if getattr(self, name[2:]) is not None)),
            ("u_occlusion_strength", self.occlusion_strength),
            ("u_alpha_cutoff", self.alpha_cutoff if self.alpha_mode == "mask" else -1.0),
            ("u_double_sided", self.double_sided),
        ):
            if name in program:
                program[name].value = value
        if "u_uv_transforms" in program:  # mat3x2: three columns of two
            program["u_uv_transforms"].write(
                np.ascontiguousarray(self.uv_transforms.transpose(0, 2, 1)).tobytes())
        for name, unit in TEXTURE_UNITS.items():
            if name in program:
                texture = getattr(self, name[2:])
                if texture is None:
                    texture = FLAT_NORMAL if name == "u_normal_texture" else WHITE
                texture.texture(ctx).use(unit)
                program[name].value = unit


DEFAULT_PBR_MATERIAL = PbrMaterial()  # white, rough, non-metal: an asset slot with no material
