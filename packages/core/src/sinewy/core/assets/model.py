"""The asset data model: what a converted ``.snw`` file holds (docs/architecture.md).

The same dataclasses are built by the converter (owning arrays) and by ``load_asset`` (read-only
views into the mapped file). Dtypes and shapes are the contract; ``validate.py`` checks them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .clipcodec import ClipKeys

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


@dataclass
class Asset:
    """Everything one converted file holds."""

    nodes: Nodes
    meshes: list[Mesh] = field(default_factory=list)
    skins: list[Skin] = field(default_factory=list)
    clips: list[Clip] = field(default_factory=list)
    metadata: dict[str, Any] = field(default_factory=dict)
