"""The ``.snw`` asset format: data model, writer, reader (see docs/format.md)."""

from .model import (
    CHANNEL_NAMES,
    MAX_IMAGE_PIXELS,
    ROTATION,
    SCALE,
    TRANSLATION,
    Asset,
    AssetFormatError,
    Clip,
    ImageData,
    MaterialData,
    Mesh,
    MorphTargets,
    Nodes,
    Skin,
)
from .reader import SectionInfo, load_asset, read_sections
from .writer import write_asset

__all__ = [
    "CHANNEL_NAMES",
    "MAX_IMAGE_PIXELS",
    "ROTATION",
    "SCALE",
    "TRANSLATION",
    "Asset",
    "AssetFormatError",
    "Clip",
    "ImageData",
    "MaterialData",
    "Mesh",
    "MorphTargets",
    "Nodes",
    "SectionInfo",
    "Skin",
    "load_asset",
    "read_sections",
    "write_asset",
]
