"""The byte layout of a ``.snw`` file: header, section table and the record of every section
kind (docs/format.md). ``LAYOUT_HASH`` is derived from all of them, so a reader built with other
records refuses a file instead of reading garbage."""

from __future__ import annotations

import hashlib
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from ..bvh import NODE as BVH_NODE_RECORD

MAGIC = b"SNWASSET"
VERSION = 4  # 3: 16-bit vertex layout, optional corner map, materials/images, blend shapes,
#              bit-packed delta-coded clip tracks (kinds 80-82); 4: the clip codec's
#              constants in the layout hash, clip events (120-121), glTF's material fields and
#              mesh tangents, UV1, colours (90-92), collision meshes with
#              their BVH (100-103)
#: The command a refused file of another version is converted again with.
CONVERT_AGAIN = "sinewy convert {source} -o {output}"  # picks the front-end by extension
ALIGN = 16

HEADER = np.dtype([
    ("magic", "S8"),
    ("version", "<u4"),
    ("section_count", "<u4"),
    ("layout_hash", "<u8"),
    ("file_size", "<u8"),
    ("table_crc", "<u4"),  # crc32 of the section table
    ("header_crc", "<u4"),  # crc32 of these 48 bytes with header_crc zero
    ("reserved", "<u8"),
])
SECTION = np.dtype([
    ("kind", "<u4"),
    ("owner", "<u4"),  # index of the mesh / skin / clip the section belongs to; 0 for the asset
    ("offset", "<u8"),
    ("size", "<u8"),
    ("count", "<u4"),  # records
    ("crc32", "<u4"),  # of the section's size bytes
])
STR_REF = np.dtype([("offset", "<u4"), ("length", "<u4")])  # UTF-8 bytes in the string table
MESH_RECORD = np.dtype([
    ("name", STR_REF),
    ("node", "<i4"),
    ("flags", "<u4"),  # MESH_CORNER_MAP | MESH_SKIN_TO_NODE
    ("geometry_to_node", "<f4", (4, 4)),
    ("uv_range", "<f4", (4,)),  # min u, min v, extent u, extent v of the unorm16 UVs
    ("skin_to_node", "<f4", (4, 4)),  # identity unless MESH_SKIN_TO_NODE
])
MESH_CORNER_MAP = 1  # the mesh_corner_vertices section holds the source-corner map
MESH_SKIN_TO_NODE = 2  # skinned positions are in node space (Mesh.skin_to_node)
MESH_FLAGS = MESH_CORNER_MAP | MESH_SKIN_TO_NODE
SKIN_RECORD = np.dtype([("mesh", "<i4"), ("influences", "<u4")])  # joints/weights per vertex
INFLUENCES = (4, 8)  # the influence widths a skin may have
CLIP_RECORD = np.dtype([
    ("name", STR_REF),
    ("duration", "<f8"),
    ("sample_rate", "<f8"),
    ("source_fps", "<f8"),
    ("start_time", "<f8"),
    ("frames", "<u4"),  # samples at sample_rate: key frames lie in 0..frames-1
    ("reserved", "<u4"),
])
#: One animation track of a clip (docs/format.md, Clip tracks): the node and channel it animates
#: and how its keys are stored (``format`` bit fields, ``step`` of the quantisation grid).
TRACK_RECORD = np.dtype([("node", "<u2"), ("channel", "u1"), ("format", "u1"), ("step", "u1")])
#: The numbers of the clip track stream (docs/format.md, Clip tracks; ``clipcodec`` reads them
#: here): value codings, key modes, residual rows per segment, the widest field. They are part
#: of the layout hash: a reader with another segment length refuses the file.
CLIP_CODEC = {"raw": 0, "delta1": 1, "delta2": 2, "delta3": 3,
              "every": 0, "bitset": 1, "single": 2, "segment": 16, "max_width": 56}
MAX_FRAMES = 65536  # samples a clip may hold
MATERIAL_RECORD = np.dtype([
    ("name", STR_REF),
    ("base_color", "<f4", (4,)),  # linear RGBA
    ("emissive", "<f4", (3,)),  # linear RGB
    ("metallic", "<f4"),
    ("roughness", "<f4"),
    ("base_color_texture", "<i4"),  # index into images, -1: none
    ("metallic_roughness_texture", "<i4"),
    ("normal_texture", "<i4"),
    ("normal_scale", "<f4"),
    ("occlusion_texture", "<i4"),
    ("occlusion_strength", "<f4"),
    ("emissive_texture", "<i4"),
    ("alpha_cutoff", "<f4"),
    ("alpha_mode", "u1"),  # 0 OPAQUE, 1 MASK, 2 BLEND
    ("double_sided", "u1"),  # 0 or 1
    ("uv_sets", "u1", (5,)),  # per texture slot (model.TEXTURE_SLOTS): UV set 0 or 1
    ("reserved", "u1"),  # zero
    ("uv_transforms", "<f4", (5, 2, 3)),  # per texture slot: uv' = M @ (u, v, 1)
])
IMAGE_RECORD = np.dtype([
    ("name", STR_REF),
    ("width", "<u4"),
    ("height", "<u4"),
    ("offset", "<u8"),  # bytes into image_data
    ("size", "<u8"),
])
BLEND_CHANNEL_RECORD = np.dtype([
    ("name", STR_REF),
    ("first_shape", "<u4"),
    ("shape_count", "<u4"),
    ("weight", "<f4"),  # the un-animated scene's weight
])
BLEND_SHAPE_RECORD = np.dtype([
    ("name", STR_REF),
    ("full_weight", "<f4"),  # the channel weight at which the shape applies fully
    ("first", "<u4"),  # into blend_vertices / blend_position_deltas / blend_normal_deltas
    ("count", "<u4"),
])
#: One collision mesh: its rows of the collision_positions / collision_triangles / bvh_nodes
#: sections (each mesh's triangles and tree nodes index its own rows from 0).
COLLISION_MESH_RECORD = np.dtype([
    ("name", STR_REF),
    ("node", "<i4"),
    ("first_vertex", "<u4"),
    ("vertex_count", "<u4"),
    ("first_triangle", "<u4"),
    ("triangle_count", "<u4"),
    ("first_node", "<u4"),
    ("node_count", "<u4"),
])


class Owner(IntEnum):
    """Which table a section's ``owner`` indexes."""

    ASSET = 0
    MESH = 1
    SKIN = 2
    CLIP = 3


class Kind(IntEnum):
    """Section kinds. The number is stored in the section table."""

    STRINGS = 1
    METADATA = 2
    NODE_NAMES = 10
    NODE_PARENTS = 11
    NODE_LEVELS = 12
    NODE_TRANSLATION = 13
    NODE_ROTATION = 14
    NODE_SCALE = 15
    NODE_IS_BONE = 16
    MESHES = 20
    SKINS = 21
    CLIPS = 22
    MESH_POSITIONS = 30
    MESH_NORMALS = 31
    MESH_UVS = 32
    MESH_INDICES_U16 = 33
    MESH_INDICES_U32 = 34
    MESH_SUBMESHES = 35
    MESH_MATERIALS = 36
    MESH_CORNER_VERTICES = 37
    SKIN_JOINTS = 40
    SKIN_WEIGHTS = 41
    SKIN_BONES = 42
    SKIN_INVERSE_BIND = 43
    MATERIALS = 60
    IMAGES = 61
    IMAGE_DATA = 62
    MESH_MATERIAL_IDS = 63
    BLEND_CHANNELS = 70
    BLEND_SHAPES = 71
    BLEND_VERTICES = 72
    BLEND_POSITION_DELTAS = 73
    BLEND_NORMAL_DELTAS = 74
    WEIGHT_CHANNEL = 75
    WEIGHT_KEY_OFFSET = 76
    WEIGHT_KEY_FRAMES = 77
    WEIGHT_VALUES = 78
    CLIP_TRACKS = 80
    CLIP_WIDTHS = 81
    CLIP_BITS = 82
    MESH_TANGENTS = 90
    MESH_UVS1 = 91
    MESH_COLORS = 92
    CLIP_EVENT_NAMES = 120
    CLIP_EVENT_TIMES = 121
    COLLISION_MESHES = 100
    COLLISION_POSITIONS = 101
    COLLISION_TRIANGLES = 102
    BVH_NODES = 103


class SectionSpec(NamedTuple):
    """One section kind: the numpy record of one item, its owner table and the model field."""

    record: np.dtype
    owner: Owner
    field: str  # attribute of Nodes / Mesh / Skin / Clip ('' for the asset-level tables)


def _spec(base: str, shape: tuple[int, ...], owner: Owner, field: str) -> SectionSpec:
    return SectionSpec(np.dtype((base, shape)) if shape else np.dtype(base), owner, field)


A, M, S, C = Owner.ASSET, Owner.MESH, Owner.SKIN, Owner.CLIP
SPECS: dict[Kind, SectionSpec] = {
    Kind.STRINGS: _spec("u1", (), A, ""),
    Kind.METADATA: _spec("u1", (), A, ""),
    Kind.NODE_NAMES: SectionSpec(STR_REF, A, "names"),
    Kind.NODE_PARENTS: _spec("<i4", (), A, "parents"),
    Kind.NODE_LEVELS: _spec("<i4", (2,), A, "levels"),
    Kind.NODE_TRANSLATION: _spec("<f4", (3,), A, "translation"),
    Kind.NODE_ROTATION: _spec("<f4", (4,), A, "rotation"),
    Kind.NODE_SCALE: _spec("<f4", (3,), A, "scale"),
    Kind.NODE_IS_BONE: _spec("?", (), A, "is_bone"),
    Kind.MESHES: SectionSpec(MESH_RECORD, A, ""),
    Kind.SKINS: SectionSpec(SKIN_RECORD, A, ""),
    Kind.CLIPS: SectionSpec(CLIP_RECORD, A, ""),
    Kind.MESH_POSITIONS: _spec("<f4", (3,), M, "positions"),
    Kind.MESH_NORMALS: _spec("<i2", (2,), M, "normals_oct16"),
    Kind.MESH_UVS: _spec("<u2", (2,), M, "uvs_unorm16"),
    Kind.MESH_INDICES_U16: _spec("<u2", (), M, "indices"),
    Kind.MESH_INDICES_U32: _spec("<u4", (), M, "indices"),
    Kind.MESH_SUBMESHES: _spec("<i4", (3,), M, "submeshes"),
    Kind.MESH_MATERIALS: SectionSpec(STR_REF, M, "materials"),
    Kind.MESH_CORNER_VERTICES: _spec("<u4", (), M, "corner_vertices"),  # 0 records: none
    # V * influences records: the reader shapes them (V, influences) from the skin record
    Kind.SKIN_JOINTS: _spec("<u2", (), S, "joints"),
    Kind.SKIN_WEIGHTS: _spec("<u2", (), S, "weights_unorm16"),
    Kind.SKIN_BONES: _spec("<i4", (), S, "bones"),
    Kind.SKIN_INVERSE_BIND: _spec("<f4", (4, 4), S, "inverse_bind"),
    Kind.MATERIALS: SectionSpec(MATERIAL_RECORD, A, ""),
    Kind.IMAGES: SectionSpec(IMAGE_RECORD, A, ""),
    Kind.IMAGE_DATA: _spec("u1", (), A, ""),
    Kind.MESH_MATERIAL_IDS: _spec("<i4", (), M, "material_ids"),
    # a mesh's blend shapes (0 records each for a mesh without)
    Kind.BLEND_CHANNELS: SectionSpec(BLEND_CHANNEL_RECORD, M, "morph_targets.channel_shapes"),
    Kind.BLEND_SHAPES: SectionSpec(BLEND_SHAPE_RECORD, M, "morph_targets.shape_ranges"),
    Kind.BLEND_VERTICES: _spec("<u4", (), M, "morph_targets.vertices"),
    Kind.BLEND_POSITION_DELTAS: _spec("<f4", (3,), M, "morph_targets.position_deltas"),
    Kind.BLEND_NORMAL_DELTAS: _spec("<f4", (3,), M, "morph_targets.normal_deltas"),
    # a clip's blend channel weight tracks
    Kind.WEIGHT_CHANNEL: _spec("<u4", (), C, "weight_channel"),
    Kind.WEIGHT_KEY_OFFSET: _spec("<u4", (), C, "weight_key_offset"),
    Kind.WEIGHT_KEY_FRAMES: _spec("<u2", (), C, "weight_key_frames"),
    Kind.WEIGHT_VALUES: _spec("<f4", (), C, "weight_values"),
    # a clip's transform tracks (docs/format.md, Clip tracks)
    Kind.CLIP_TRACKS: SectionSpec(TRACK_RECORD, C, "tracks"),
    Kind.CLIP_WIDTHS: _spec("u1", (), C, "widths"),
    Kind.CLIP_BITS: _spec("u1", (), C, "bits"),
    # a mesh's tangents, xyz unit and handedness w = +-1 (0 records: none)
    Kind.MESH_TANGENTS: _spec("<f4", (4,), M, "tangents"),
    Kind.MESH_UVS1: _spec("<f4", (2,), M, "uvs1"),  # the second UV set (0 records: none)
    Kind.MESH_COLORS: _spec("<f4", (4,), M, "colors"),  # linear RGBA (0 records: none)
    # a clip's named times (docs/format.md, Clip events): event e is event_names[e] at
    # event_times[e] seconds
    Kind.CLIP_EVENT_NAMES: SectionSpec(STR_REF, C, "event_names"),
    Kind.CLIP_EVENT_TIMES: _spec("<f8", (), C, "event_times"),
    # the collision meshes, every mesh's rows one after another (docs/format.md)
    Kind.COLLISION_MESHES: SectionSpec(COLLISION_MESH_RECORD, A, ""),
    Kind.COLLISION_POSITIONS: _spec("<f4", (3,), A, "collision_meshes.positions"),
    Kind.COLLISION_TRIANGLES: _spec("<u4", (3,), A, "collision_meshes.triangles"),
    Kind.BVH_NODES: SectionSpec(BVH_NODE_RECORD, A, "collision_meshes.bvh"),
}
#: The optional per-vertex mesh sections (0 records: the mesh has none), and their widths.
OPTIONAL_VERTEX_KINDS = {Kind.MESH_TANGENTS: 4, Kind.MESH_UVS1: 2, Kind.MESH_COLORS: 4}
del A, M, S, C


def _layout_hash() -> int:
    parts = [repr(HEADER.descr), repr(SECTION.descr)]
    parts += [f"{int(kind)}:{kind.name}:{spec.owner.name}:{spec.field}"
              f":{spec.record.base.descr}:{spec.record.shape}" for kind, spec in SPECS.items()]
    parts += [f"clip codec {name}={value}" for name, value in CLIP_CODEC.items()]
    digest = hashlib.blake2b("\n".join(parts).encode(), digest_size=8).digest()
    return int.from_bytes(digest, "little")


LAYOUT_HASH = _layout_hash()


def aligned(offset: int) -> int:
    """``offset`` rounded up to the section alignment."""
    return -(-offset // ALIGN) * ALIGN
