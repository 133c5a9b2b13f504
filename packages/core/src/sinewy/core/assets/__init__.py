"""The ``.snw`` asset format: data model, writer, reader (see docs/format.md)."""

from .model import (
    CHANNEL_NAMES,
    ROTATION,
    SCALE,
    TRANSLATION,
    Asset,
    AssetFormatError,
    Clip,
    Mesh,
    Nodes,
    Skin,
)
from .quantise import (
    dequantise_rotations,
    dequantise_vectors,
    quantise_rotations,
    quantise_vectors,
)

__all__ = [
    "CHANNEL_NAMES",
    "ROTATION",
    "SCALE",
    "TRANSLATION",
    "Asset",
    "AssetFormatError",
    "Clip",
    "Mesh",
    "Nodes",
    "Skin",
    "dequantise_rotations",
    "dequantise_vectors",
    "quantise_rotations",
    "quantise_vectors",
]
