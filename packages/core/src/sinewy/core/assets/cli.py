"""``sinewy asset info FILE.snw [--json]``: describe a converted file."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from .clipcodec import storage_layout
from .layout import LAYOUT_HASH, VERSION
from .model import Asset, AssetFormatError
from .reader import load_asset, read_sections


def add_asset_command(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``asset`` (with ``info``) to the ``sinewy`` CLI; the chosen command is
    ``options.func(options) -> int`` (the exit code)."""
    asset = subparsers.add_parser("asset", help="inspect .snw asset files")
    commands = asset.add_subparsers(dest="asset_command", required=True)
    info = commands.add_parser("info", help="describe a converted .snw file")
    info.add_argument("file", metavar="FILE.snw", help="the file to describe")
    info.add_argument("--json", action="store_true", help="print one JSON object")
    info.set_defaults(func=run_info)
    return asset


def run_info(options: argparse.Namespace) -> int:
    """Print the description of ``options.file``; errors are one line on stderr, exit code 1."""
    try:
        info = describe(options.file)
    except AssetFormatError as error:
        print(f"sinewy asset info: error: {error}", file=sys.stderr)
        return 1
    print(json.dumps(info, indent=2, allow_nan=False) if options.json else _text(info))
    return 0


def describe(path: str) -> dict[str, Any]:
    """The description ``sinewy asset info --json`` prints: sections, meshes, skins, nodes,
    clips and metadata of a checked, loaded file."""
    sections = read_sections(path)
    asset = load_asset(path)
    return {
        "file": str(path),
        "format_version": VERSION,
        "layout_hash": f"{LAYOUT_HASH:#018x}",
        "size": Path(path).stat().st_size,
        "sections": [{"kind": s.kind.name.lower(), "owner": s.owner, "offset": s.offset,
                      "size": s.size, "count": s.count, "crc32": f"{s.crc32:#010x}"}
                     for s in sections],
        "nodes": len(asset.nodes),
        "bones": int(np.count_nonzero(asset.nodes.is_bone)),
        "meshes": [{"name": m.name, "node": m.node, "node_name": asset.nodes.names[m.node],
                    "vertices": m.vertex_count, "triangles": m.triangle_count,
                    "index_type": str(m.indices.dtype), "submeshes": len(m.submeshes),
                    "materials": m.materials, "material_ids": m.material_ids.tolist(),
                    "corners": None if m.corner_vertices is None else len(m.corner_vertices),
                    "blend_channels": [] if m.morph_targets is None else
                    m.morph_targets.channel_names,
                    "skin_to_node": m.skin_to_node is not None}
                   for m in asset.meshes],
        "skins": [{"mesh": s.mesh, "bones": len(s.bones), "influences": s.influences}
                  for s in asset.skins],
        "clips": [_clip(asset, i) for i in range(len(asset.clips))],
        "materials": [{"name": m.name, "base_color": m.base_color.tolist(),
                       "emissive": m.emissive.tolist(), "metallic": m.metallic,
                       "roughness": m.roughness, "base_color_texture": m.base_color_texture}
                      for m in asset.materials],
        "images": [{"name": i.name, "width": i.width, "height": i.height, "format": i.format,
                    "bytes": len(i.data)} for i in asset.images],
        "metadata": _plain(asset.metadata),
    }


def _clip(asset: Asset, i: int) -> dict[str, Any]:
    clip = asset.clips[i]
    return {"name": clip.name, "duration": clip.duration, "sample_rate": clip.sample_rate,
            "source_fps": clip.source_fps, "start_time": clip.start_time,
            "frames": clip.frames, "tracks": clip.track_count,
            "keys": int(storage_layout(clip).key_offset[-1]), "stored_bytes": clip.stored_bytes,
            "weight_tracks": len(clip.weight_channel)}


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value.tolist() if isinstance(value, np.ndarray) else value


def _text(info: dict[str, Any]) -> str:
    lines = [f"{info['file']}: {info['size']} bytes, format {info['format_version']}, "
             f"{len(info['sections'])} sections",
             f"  nodes: {info['nodes']} ({info['bones']} bones)"]
    lines += [f"  mesh {m['name']!r} on node {m['node_name']!r}: {m['vertices']} vertices, "
              f"{m['triangles']} triangles ({m['index_type']}), {m['submeshes']} submeshes, "
              f"materials {m['materials']}"
              + (f", blend channels {m['blend_channels']}" if m["blend_channels"] else "")
              for m in info["meshes"]]
    lines += [f"  skin of mesh {s['mesh']}: {s['bones']} bones, {s['influences']} influences "
              "per vertex" for s in info["skins"]]
    lines += [f"  clip {c['name']!r}: {c['duration']:.3f} s at {c['sample_rate']:g} Hz "
              f"(source {c['source_fps']:g} fps, {c['frames']} frames), {c['tracks']} tracks, "
              f"{c['keys']} keys, {c['stored_bytes']} bytes, {c['weight_tracks']} blend weight "
              "tracks" for c in info["clips"]]
    lines += [f"  material {m['name']!r}: base colour "
              f"({', '.join(f'{c:.4g}' for c in m['base_color'])}), metallic {m['metallic']:.3g}, "
              f"roughness {m['roughness']:.3g}, texture {m['base_color_texture']}"
              for m in info["materials"]]
    lines += [f"  image {i['name']!r}: {i['width']}x{i['height']} {i['format']}, {i['bytes']} "
              "bytes" for i in info["images"]]
    lines += [f"  {key}: {value}" for key, value in sorted(info["metadata"].items())]
    return "\n".join(lines)
