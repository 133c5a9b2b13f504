"""The asset data model: what a converted ``.snw`` file holds (docs/architecture.md).

The same dataclasses are built by the converter (owning arrays) and by ``load_asset`` (read-only
views into the buffer the file was read into). Dtypes and shapes are the contract;
``validate.py`` checks them.

Normals, UVs and skin weights have two forms: float32 for code (``Mesh.normals``, ``Mesh.uvs``,
``Skin.weights``) and the 16-bit form the file and the GPU hold (``Mesh.normals_oct16``,
``Mesh.uvs_unorm16`` with ``Mesh.uv_range``, ``Skin.weights_unorm16``). Either may be given;
the other is made from it on first use and cached (a loaded file decodes on first use), and
setting one form drops the other.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from sinewy.core.errors import SinewyError

from . import packing

if TYPE_CHECKING:
    from .clipcodec import ClipKeys

TRANSLATION = 0
ROTATION = 1
SCALE = 2
CHANNEL_NAMES = ("translation", "rotation", "scale")


class AssetFormatError(SinewyError, ValueError):
    """A ``.snw`` file (or an asset given to the writer) is not what the format expects."""


class _Form:
    """One form of a value kept in two forms (float32 / stored 16-bit): reading it when only
    the other form is set makes it from that one (cached); setting it drops the other form.
    ``None`` sets nothing. Used as a dataclass field (``required``: no default) or a property.
    """

    def __init__(self, side: str, other: str, make: Callable[[Any], Any], *,
                 required: bool = False) -> None:
        self.side, self.other, self.make, self.required = side, other, make, required

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    def __get__(self, obj: Any, owner: type | None = None) -> Any:
        if obj is None:
            if self.required:
                raise AttributeError(self.name)  # a dataclass field without a default
            return self
        forms = obj.__dict__.setdefault("_forms", {})
        if self.name not in forms:
            if not any(key in forms for key in _SIDES[self.other]):
                raise AttributeError(f"{type(obj).__name__} has no {self.name} (nor its "
                                     f"{'/'.join(_SIDES[self.other])})")
            forms.update(self.make(obj))
        return forms[self.name]

    def __set__(self, obj: Any, value: Any) -> None:
        if value is None:
            return
        forms = obj.__dict__.setdefault("_forms", {})
        for key in _SIDES[self.other]:
            forms.pop(key, None)
        forms[self.name] = value


def has_form(obj: Any, name: str) -> bool:
    """Whether ``obj`` holds the form ``name`` now (without making it from the other)."""
    return name in obj.__dict__.get("_forms", {})


_SIDES = {"normals": ("normals",), "normals_stored": ("normals_oct16",),
          "uvs": ("uvs",), "uvs_stored": ("uvs_unorm16", "uv_range"),
          "weights": ("weights",), "weights_stored": ("weights_unorm16",)}


def _encode_uvs(mesh: Mesh) -> dict[str, np.ndarray]:
    value_range = packing.uv_range(mesh.uvs)
    return {"uvs_unorm16": packing.encode_uvs(mesh.uvs, value_range), "uv_range": value_range}


def _decode_uvs(mesh: Mesh) -> dict[str, np.ndarray]:
    return {"uvs": packing.decode_uvs(mesh.uvs_unorm16, mesh.uv_range)}


@dataclass
class Nodes:
    """The node hierarchy in depth order (``parents[i] < i``) with the rest-pose local TRS."""

    names: list[str]
    parents: np.ndarray  # int32 (N,), -1 for roots
    levels: np.ndarray  # int32 (L, 2): [start, end) rows of each depth level
    translation: np.ndarray  # float32 (N, 3)
    rotation: np.ndarray  # float32 (N, 4) xyzw
    scale: np.ndarray  # float32 (N, 3)
    is_bone: np.ndarray  # bool (N,)

    def __len__(self) -> int:
        return len(self.names)


@dataclass
class MorphTargets:
    """The blend shapes of one mesh: channels, each with one or more shapes at increasing full
    weights (in-between shapes at weights other than 1), and the shapes' sparse deltas.

    Channel ``c`` owns shapes ``channel_shapes[c, 0] : channel_shapes[c, 0] +
    channel_shapes[c, 1]``; shape ``s`` moves vertices ``vertices[a:a + n]`` by
    ``position_deltas[a:a + n]`` (normals by ``normal_deltas``) with ``a, n =
    shape_ranges[s]``, at full strength when its channel's weight is ``shape_weights[s]``.
    ``sinewy.core.morph`` plays them.
    """

    channel_names: list[str]
    channel_shapes: np.ndarray  # uint32 (C, 2): first shape, shape count (>= 1)
    channel_weights: np.ndarray  # float32 (C,): the weight of the un-animated scene
    shape_names: list[str]
    shape_weights: np.ndarray  # float32 (S,): full weight, non-zero, increasing per channel
    shape_ranges: np.ndarray  # uint32 (S, 2): first delta, delta count
    vertices: np.ndarray  # uint32 (D,): the vertex of each delta, increasing within a shape
    position_deltas: np.ndarray  # float32 (D, 3), mesh geometry space
    normal_deltas: np.ndarray  # float32 (D, 3)

    @property
    def channel_count(self) -> int:
        """C, the number of blend channels."""
        return len(self.channel_names)


@dataclass
class Mesh:
    """One mesh: de-duplicated vertices, triangles and (when stored) the source-corner map.

    ``normals`` and ``uvs`` are float32 to code; the file holds ``normals_oct16`` and
    ``uvs_unorm16`` / ``uv_range`` (see the module docstring).
    """

    name: str
    node: int  # index into Nodes
    positions: np.ndarray  # float32 (V, 3)
    normals: np.ndarray = _Form("normals", "normals_stored",  # float32 (V, 3), unit
                                lambda m: {"normals": packing.decode_normals(m.normals_oct16)},
                                required=True)
    uvs: np.ndarray = _Form("uvs", "uvs_stored", _decode_uvs, required=True)  # float32 (V, 2)
    indices: np.ndarray  # uint16 where V <= 65535 else uint32, (T*3,)
    submeshes: np.ndarray  # int32 (S, 3): first index, index count, material slot
    materials: list[str]  # material slot names
    corner_vertices: np.ndarray | None  # uint32 (C,): source polygon corner -> vertex
    geometry_to_node: np.ndarray = field(
        default_factory=lambda: np.eye(4, dtype=np.float32)
    )  # float32 (4, 4)
    material_ids: np.ndarray | None = None  # int32 (M,): slot -> Asset.materials (-1: none)
    skin_to_node: np.ndarray | None = None  # float32 (4, 4): see docs/architecture.md
    morph_targets: MorphTargets | None = None
    tangents: np.ndarray | None = None  # float32 (V, 4): unit xyz, handedness w = +-1
    uvs1: np.ndarray | None = None  # float32 (V, 2): the second UV set (MaterialData.uv_sets)
    colors: np.ndarray | None = None  # float32 (V, 4): linear RGBA vertex colours

    normals_oct16 = _Form("normals_stored", "normals",  # int16 (V, 2)
                          lambda m: {"normals_oct16": packing.encode_normals(m.normals)})
    uvs_unorm16 = _Form("uvs_stored", "uvs", _encode_uvs)  # uint16 (V, 2)
    uv_range = _Form("uvs_stored", "uvs", _encode_uvs)  # float32 (4,): min u v, extent u v

    @property
    def vertex_count(self) -> int:
        """V, the number of de-duplicated vertices."""
        return len(self.positions)

    @property
    def triangle_count(self) -> int:
        """T, the number of triangles (``len(indices) // 3``)."""
        return len(self.indices) // 3


@dataclass
class Skin:
    """Skinning of one mesh: 4 (the default) or 8 influences per vertex into ``bones``, one
    inverse bind per bone. Unused influence slots have weight 0."""

    mesh: int  # index into Asset.meshes
    joints: np.ndarray  # uint16 (V, 4) or (V, 8): indices into bones (0..K-1)
    weights: np.ndarray = _Form(  # float32, the shape of joints; each row sums to 1
        "weights", "weights_stored",
        lambda s: {"weights": packing.decode_weights(s.weights_unorm16)}, required=True)
    bones: np.ndarray  # int32 (K,): node indices
    inverse_bind: np.ndarray  # float32 (K, 4, 4): mesh geometry space -> bone space

    weights_unorm16 = _Form(  # uint16, the shape of joints; each row sums to 65535
        "weights_stored", "weights",
        lambda s: {"weights_unorm16": packing.encode_weights(s.weights)})

    @property
    def influences(self) -> int:
        """Influence slots per vertex (4 or 8): the width of ``joints`` and ``weights``."""
        return self.joints.shape[1]


@dataclass
class Clip:
    """One animation clip: its timing and the storage of its K tracks (docs/format.md, Clip
    tracks). ``tracks`` holds one ``TRACK_RECORD`` per track (node, channel, format, step);
    ``widths`` and ``bits`` hold the keys and values, read back with ``decode()``."""

    name: str
    duration: float  # seconds
    sample_rate: float  # Hz of the key frame numbers
    source_fps: float
    start_time: float  # seconds, the FBX stack's start
    frames: int  # samples: key frames lie in 0..frames-1
    tracks: np.ndarray  # TRACK_RECORD (K,)
    widths: np.ndarray  # uint8: bit widths of the first codes and residual segments
    bits: np.ndarray  # uint8: the bit stream
    # Blend channel weight tracks (W of them): track w animates the asset's blend channel
    # weight_channel[w] (channels numbered over all meshes, mesh 0's first); its keys are
    # weight_key_frames / weight_values [weight_key_offset[w]:weight_key_offset[w + 1]].
    weight_channel: np.ndarray = field(default_factory=lambda: np.zeros(0, np.uint32))
    weight_key_offset: np.ndarray = field(default_factory=lambda: np.zeros(1, np.uint32))
    weight_key_frames: np.ndarray = field(default_factory=lambda: np.zeros(0, np.uint16))
    weight_values: np.ndarray = field(default_factory=lambda: np.zeros(0, np.float32))
    # Named times (docs/format.md, Clip events): event e is event_names[e] at event_times[e] s.
    event_names: list[str] = field(default_factory=list)
    event_times: np.ndarray = field(default_factory=lambda: np.zeros(0, np.float64))

    @property
    def track_count(self) -> int:
        """K, the number of tracks."""
        return len(self.tracks)

    @property
    def track_node(self) -> np.ndarray:
        """The node each track animates (int, ``(K,)``)."""
        return np.asarray(self.tracks["node"]).astype(np.intp)

    @property
    def track_channel(self) -> np.ndarray:
        """The channel each track animates (0 T, 1 R, 2 S; ``(K,)``)."""
        return np.asarray(self.tracks["channel"]).astype(np.intp)

    @property
    def stored_bytes(self) -> int:
        """Bytes of the clip's track storage (its three sections' payloads)."""
        return int(self.tracks.nbytes + self.widths.nbytes + self.bits.nbytes)

    def decode(self) -> ClipKeys:
        """Every track decoded at once (``clipcodec.decode_clip``)."""
        from .clipcodec import decode_clip  # the codec builds on this model

        return decode_clip(self)

    def decode_track(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Track ``k`` as (key frame numbers float32 ``(n,)``, values float32 ``(n, 3|4)``);
        frames are in samples at ``sample_rate`` (divide by it for seconds)."""
        keys = self.decode()
        rows = slice(int(keys.key_offset[k]), int(keys.key_offset[k + 1]))
        width = 4 if keys.channel[k] == ROTATION else 3
        return keys.frames[rows].astype(np.float32), keys.values[rows, :width].copy()


#: The texture slots of a material, in the order of ``uv_sets`` and ``uv_transforms``.
TEXTURE_SLOTS = ("base_color", "metallic_roughness", "normal", "occlusion", "emissive")
ALPHA_OPAQUE, ALPHA_MASK, ALPHA_BLEND = 0, 1, 2  # MaterialData.alpha_mode (glTF alphaMode)


def _identity_uv_transforms() -> np.ndarray:
    return np.tile(np.eye(3, dtype=np.float32)[:2], (len(TEXTURE_SLOTS), 1, 1))


@dataclass
class MaterialData:
    """A metallic-roughness surface (glTF 2.0's model). Colours are linear; each texture is an
    index into ``Asset.images`` (-1: none), sampled with UV set ``uv_sets[slot]`` through the
    2x3 matrix ``uv_transforms[slot]`` (``uv' = M @ (u, v, 1)``, KHR_texture_transform), slots
    in ``TEXTURE_SLOTS`` order."""

    name: str
    base_color: np.ndarray  # float32 (4,) linear RGBA
    emissive: np.ndarray  # float32 (3,) linear RGB (an emissive strength multiplied in)
    metallic: float
    roughness: float
    base_color_texture: int = -1  # sRGB
    metallic_roughness_texture: int = -1  # linear: roughness in G, metallic in B
    normal_texture: int = -1  # tangent-space normal map
    normal_scale: float = 1.0
    occlusion_texture: int = -1  # linear: occlusion in R
    occlusion_strength: float = 1.0
    emissive_texture: int = -1  # sRGB
    alpha_mode: int = ALPHA_OPAQUE
    alpha_cutoff: float = 0.5  # ALPHA_MASK only
    double_sided: bool = False
    uv_sets: np.ndarray = field(
        default_factory=lambda: np.zeros(len(TEXTURE_SLOTS), np.uint8))  # uint8 (5,)
    uv_transforms: np.ndarray = field(default_factory=_identity_uv_transforms)  # f4 (5, 2, 3)


#: The most pixels any image may decode to (8192 x 8192; 256 MB as RGBA8), in every loader
#: (textures, asset images, font pages): checked from the image's header, before decoding.
MAX_IMAGE_PIXELS = 1 << 26


@dataclass
class ImageData:
    """An image as its encoded file (PNG or JPEG bytes, checked by decoding at conversion)."""

    name: str
    data: np.ndarray  # uint8 (n,): the PNG / JPEG file; read-only when loaded
    width: int
    height: int

    @property
    def format(self) -> str:
        """``"png"`` or ``"jpeg"`` (from the data's signature), ``""`` for anything else."""
        head = bytes(self.data[:8])
        return "png" if head == PNG_SIGNATURE else "jpeg" if head[:3] == JPEG_SIGNATURE else ""


PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
JPEG_SIGNATURE = b"\xff\xd8\xff"


@dataclass
class CollisionMesh:
    """A static, collision-only triangle mesh with its BVH (``sinewy.core.bvh``; docs/format.md,
    Collision meshes): ``positions`` in the space of node ``node``, ``triangles`` in the tree's
    order (leaf ranges index them). Never drawn; ``assets.collision`` picks them by name."""

    name: str
    node: int  # index into Nodes
    positions: np.ndarray  # float32 (V, 3)
    triangles: np.ndarray  # uint32 (T, 3): vertex indices
    bvh: np.ndarray  # bvh.NODE (N,): node 0 the root, children after their parent


@dataclass
class Asset:
    """Everything one converted file holds."""

    nodes: Nodes
    meshes: list[Mesh] = field(default_factory=list)
    skins: list[Skin] = field(default_factory=list)
    clips: list[Clip] = field(default_factory=list)
    metadata: dict[str, Any] = field(default_factory=dict)
    materials: list[MaterialData] = field(default_factory=list)
    images: list[ImageData] = field(default_factory=list)
    collision_meshes: list[CollisionMesh] = field(default_factory=list)

    def blend_channel_offsets(self) -> list[int]:
        """Where each mesh's blend channels start in the asset's channel numbering (the one
        ``Clip.weight_channel`` uses), and the total last: ``len(meshes) + 1`` numbers."""
        offsets = [0]
        for mesh in self.meshes:
            targets = mesh.morph_targets
            offsets.append(offsets[-1] + (targets.channel_count if targets else 0))
        return offsets
