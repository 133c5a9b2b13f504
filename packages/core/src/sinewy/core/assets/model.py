"""The asset data model: what a converted ``.snw`` file holds (docs/architecture.md).

The same dataclasses are built by the converter (owning arrays) and by ``load_asset`` (read-only
views into the buffer the file was read into). Dtypes and shapes are the contract;
``validate.py`` checks them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .quantise import dequantise_rotations, dequantise_vectors

TRANSLATION = 0
ROTATION = 1
SCALE = 2
CHANNEL_NAMES = ("translation", "rotation", "scale")


class AssetFormatError(ValueError):
    """A ``.snw`` file (or an asset given to the writer) is not what the format expects."""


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
class Mesh:
    """One mesh: de-duplicated vertices, triangles and the source-corner mapping."""

    name: str
    node: int  # index into Nodes
    positions: np.ndarray  # float32 (V, 3)
    normals: np.ndarray  # float32 (V, 3)
    uvs: np.ndarray  # float32 (V, 2)
    indices: np.ndarray  # uint16 where V <= 65535 else uint32, (T*3,)
    submeshes: np.ndarray  # int32 (S, 3): first index, index count, material
    materials: list[str]
    corner_vertices: np.ndarray  # uint32 (C,): source polygon corner -> vertex
    geometry_to_node: np.ndarray = field(
        default_factory=lambda: np.eye(4, dtype=np.float32)
    )  # float32 (4, 4)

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
    weights: np.ndarray  # float32, the shape of joints; each row sums to 1
    bones: np.ndarray  # int32 (K,): node indices
    inverse_bind: np.ndarray  # float32 (K, 4, 4): mesh geometry space -> bone space

    @property
    def influences(self) -> int:
        """Influence slots per vertex (4 or 8): the width of ``joints`` and ``weights``."""
        return self.joints.shape[1]


@dataclass
class Clip:
    """One animation clip and the storage of its K tracks (see the architecture contract).

    Track ``k`` animates channel ``track_channel[k]`` of node ``track_node[k]``; its keys are
    ``key_frames[key_offset[k]:key_offset[k+1]]``. Its values are in ``float_values`` (when not
    ``track_quantised[k]``) or ``quant_values``, starting at element ``value_offset[k]`` of that
    flat pool, ``width`` elements per key (4 for rotations, 3 for translations and scales).
    """

    name: str
    duration: float  # seconds
    sample_rate: float  # Hz of the key frame numbers
    source_fps: float
    start_time: float  # seconds, the FBX stack's start
    track_node: np.ndarray  # int32 (K,)
    track_channel: np.ndarray  # uint8 (K,)
    track_quantised: np.ndarray  # bool (K,)
    key_offset: np.ndarray  # uint32 (K+1,)
    key_frames: np.ndarray  # uint16 (total keys,)
    value_offset: np.ndarray  # uint32 (K,): element offset in the pool of the track's format
    float_values: np.ndarray  # float32 flat pool
    quant_values: np.ndarray  # uint16 flat pool
    track_range: np.ndarray  # float32 (K, 6): min xyz, extent xyz of quantised T/S tracks

    @property
    def track_count(self) -> int:
        """K, the number of tracks."""
        return len(self.track_node)

    def track_slices(self, k: int) -> tuple[slice, slice]:
        """(slice of ``key_frames``, slice of the track's value pool) of track ``k``."""
        first, end = int(self.key_offset[k]), int(self.key_offset[k + 1])
        width = 4 if self.track_channel[k] == ROTATION else 3
        start = int(self.value_offset[k])
        return slice(first, end), slice(start, start + (end - first) * width)

    def decode_track(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Track ``k`` as (key frame numbers float32 (n,), values float32 (n, 3|4)).

        Quantised values are dequantised per the contract; frames are in samples at
        ``sample_rate`` (divide by it for seconds).
        """
        keys, values = self.track_slices(k)
        frames = self.key_frames[keys].astype(np.float32)
        width = 4 if self.track_channel[k] == ROTATION else 3
        if not self.track_quantised[k]:
            return frames, self.float_values[values].reshape(-1, width).astype(np.float32)
        quant = self.quant_values[values].reshape(-1, width)
        if width == 4:
            return frames, dequantise_rotations(quant)
        return frames, dequantise_vectors(quant, self.track_range[k])


@dataclass
class Asset:
    """Everything one converted file holds."""

    nodes: Nodes
    meshes: list[Mesh] = field(default_factory=list)
    skins: list[Skin] = field(default_factory=list)
    clips: list[Clip] = field(default_factory=list)
    metadata: dict[str, Any] = field(default_factory=dict)
