"""``sinewy asset info FILE.snw [--json]``: describe a converted file."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..math import trs_compose, world_matrices
from ..skinning import LinearBlendSkin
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
    """The description ``sinewy asset info --json`` prints: sections, meshes (with their
    rest-pose bounds in metres), skins, nodes, the skeleton's height, clips and metadata of a
    checked, loaded file."""
    sections = read_sections(path)
    asset = load_asset(path)
    world = rest_world(asset)
    bounds = [mesh_bounds(asset, i, world) for i in range(len(asset.meshes))]
    bones = world[np.asarray(asset.nodes.is_bone, bool), :3, 3]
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
                    "skin_to_node": m.skin_to_node is not None, **box}
                   for m, box in zip(asset.meshes, bounds, strict=True)],
        "bounds": _union(bounds),
        "skeleton_height": float(np.ptp(bones[:, 1])) if len(bones) else None,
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


def rest_world(asset: Asset) -> np.ndarray:
    """Every node's world matrix in the rest pose, float64 ``(N, 4, 4)``."""
    nodes = asset.nodes
    local = trs_compose(np.asarray(nodes.translation, np.float64),
                        np.asarray(nodes.rotation, np.float64), np.asarray(nodes.scale, np.float64))
    return world_matrices(local, np.asarray(nodes.parents), np.asarray(nodes.levels))


def mesh_bounds(asset: Asset, index: int, world: np.ndarray) -> dict[str, Any]:
    """Mesh ``index``'s axis-aligned box in world space at rest (skinned by its bind pose, with
    the same kernel as the runtime): ``bounds_min``, ``bounds_max`` and ``size`` in metres."""
    mesh = asset.meshes[index]
    positions = np.asarray(mesh.positions, np.float64)
    skin = next((s for s in asset.skins if s.mesh == index), None)
    if not len(positions):
        return {"bounds_min": None, "bounds_max": None, "size": None}
    if skin is None:
        matrix = world[mesh.node] @ np.asarray(mesh.geometry_to_node, np.float64)
        placed = positions @ matrix[:3, :3].T + matrix[:3, 3]
    else:
        place = None if mesh.skin_to_node is None else (mesh.node, mesh.skin_to_node)
        placed = LinearBlendSkin(skin.joints, skin.weights, positions, bones=skin.bones,
                                 inverse_bind=skin.inverse_bind, place=place,
                                 dtype=np.float64).skin_world(world)
    low, high = placed.min(axis=0), placed.max(axis=0)
    return {"bounds_min": low.tolist(), "bounds_max": high.tolist(),
            "size": (high - low).tolist()}


def _union(boxes: list[dict[str, Any]]) -> dict[str, Any] | None:
    found = [b for b in boxes if b["bounds_min"] is not None]
    if not found:
        return None
    low = np.min([b["bounds_min"] for b in found], axis=0)
    high = np.max([b["bounds_max"] for b in found], axis=0)
    return {"min": low.tolist(), "max": high.tolist(), "size": (high - low).tolist()}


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


def _vector(values: list[float]) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in values) + ")"


def _text(info: dict[str, Any]) -> str:
    lines = [f"{info['file']}: {info['size']} bytes, format {info['format_version']}, "
             f"{len(info['sections'])} sections",
             f"  nodes: {info['nodes']} ({info['bones']} bones)"]
    if info["bounds"] is not None:
        box = info["bounds"]
        lines.append(f"  bounds at rest: {_vector(box['min'])} to {_vector(box['max'])}, size "
                     f"{_vector(box['size'])} m"
                     + ("" if info["skeleton_height"] is None else
                        f"; skeleton {info['skeleton_height']:.3f} m tall"))
    lines += [f"  mesh {m['name']!r} on node {m['node_name']!r}: {m['vertices']} vertices, "
              f"{m['triangles']} triangles ({m['index_type']}), {m['submeshes']} submeshes, "
              f"materials {m['materials']}"
              + ("" if m["size"] is None else f", size {_vector(m['size'])} m")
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
