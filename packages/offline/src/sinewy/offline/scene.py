"""The raw scene every front-end produces: plain numpy data in engine space, before reduction.

Everything here is already converted to the engine's convention (metres, Y up, right-handed,
xyzw quaternions, column-vector matrices); nothing refers to the source's reader any more, so
these objects pickle across the worker-process boundary.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from sinewy.core.assets import ImageData, MaterialData, Mesh, Nodes


@dataclass
class RawClip:
    """One animation stack baked densely: local TRS of every node at every sample.

    ``translation (F, N, 3)``, ``rotation (F, N, 4)`` xyzw (hemisphere-continuous per node),
    ``scale (F, N, 3)``, float32; frame ``f`` is at ``start_time + f / sample_rate`` seconds and
    the last frame is at ``start_time + duration`` (``F = round(duration * sample_rate) + 1``).
    ``N`` is the node count of the scene's ``Nodes`` in the same order. ``weights (F, C)``
    float32 are the blend channel weights at each sample, channels numbered over all meshes
    (mesh 0's first, as ``Clip.weight_channel``).
    """

    name: str
    start_time: float
    duration: float
    sample_rate: float
    source_fps: float
    translation: np.ndarray
    rotation: np.ndarray
    scale: np.ndarray
    weights: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), np.float32))


@dataclass
class RawSkin:
    """A mesh's skin with every influence kept (before the top-N cut).

    ``joints`` int32 ``(V, M)`` index ``bones`` (0..K-1) and are 0 where the weight is 0;
    ``weights`` float32 ``(V, M)`` normalised per vertex, sorted by decreasing weight;
    ``bones`` int32 ``(K,)`` node indices; ``inverse_bind`` float32 ``(K, 4, 4)`` mesh geometry
    space (engine units) to bone space. ``V`` is the de-duplicated vertex count of the mesh.
    ``bind_pose`` float64 ``(4, 4)`` is the mesh node's world matrix in the file's bind pose
    (engine space), ``None`` where the file has none.
    """

    mesh: int
    joints: np.ndarray
    weights: np.ndarray
    bones: np.ndarray
    inverse_bind: np.ndarray
    bind_pose: np.ndarray | None = None


@dataclass
class RawScene:
    """What a front-end read from one source file, in engine space. Each mesh keeps its
    source-corner map (``corner_vertices``); the converter stores it only when asked."""

    nodes: Nodes
    meshes: list[Mesh]
    skins: list[RawSkin]
    clips: list[RawClip]
    metadata: dict[str, Any] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    materials: list[MaterialData] = field(default_factory=list)
    images: list[ImageData] = field(default_factory=list)
