"""The shared back half of every front-end: a ``RawScene`` cut to its influences, its clips
reduced, its sidecar's events put on them, written atomically bound to its cache key
(``convert_raw``); and the digest of the code that decides an output's bytes
(``code_digest``), which each front-end's converter version extends with its own code.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import sinewy.core.assets as asset_format
import sinewy.core.blas as core_blas
import sinewy.core.bvh as core_bvh
import sinewy.core.math as core_math
import sinewy.core.paths as core_paths
import sinewy.core.skinning as core_skinning
import sinewy.core.tracks as core_tracks
from sinewy.core.assets import Asset, AssetFormatError, Skin
from sinewy.core.assets.collision import split_collision_meshes

from . import morphs
from . import reduce as reduction
from .cache import cache_key, make_folder, write_bound
from .errors import ConvertError
from .events import apply_events, sidecar_path
from .reduce import check_work, reduce_clip
from .scene import RawClip, RawScene
from .skins import MAX_INFLUENCES, influence_error_mm, top_influences

#: The source folders whose code decides an output's bytes: this pipeline (its reducer), the
#: format and the batch math the reducer and the influence cut run on; and the single core
#: modules it samples tracks, skins vertices and finds texture files with. A front-end adds
#: its own folders (``code_digest``).
DIGESTED_FOLDERS = (Path(__file__).parent, Path(reduction.__file__).parent,
                    Path(asset_format.__file__).parent, Path(core_math.__file__).parent)
# (core.blas: the BLAS thread count can move the last bit of the reduction's products)
DIGESTED_FILES = (Path(core_tracks.__file__), Path(core_skinning.__file__),
                  Path(core_paths.__file__), Path(core_blas.__file__), Path(core_bvh.__file__))
#: Bytes of one stored vertex: position float32 x3, octahedral normal and uv 2 x 16 bits each.
_VERTEX_BYTES = 3 * 4 + 2 * 2 + 2 * 2
#: Bytes of one vertex's skin influence: joint uint16, weight unorm16.
_INFLUENCE_BYTES = 2 + 2


def code_digest(folders: Iterable[Path] = ()) -> str:
    """A digest of the source in ``DIGESTED_FOLDERS``, ``DIGESTED_FILES`` and a front-end's
    ``folders``, so that any change of the code that writes an asset changes that front-end's
    converter version (and so invalidates cached outputs)."""
    digest = hashlib.sha256()
    sources = [s for folder in (*DIGESTED_FOLDERS, *folders) for s in sorted(folder.glob("*.py"))]
    for source in (*sources, *DIGESTED_FILES):
        digest.update(source.name.encode() + b"\0" + source.read_bytes())
    return digest.hexdigest()[:12]


def check_options(max_error_mm: float, influences: int, quantise: bool,
                  corner_map: bool = False) -> dict[str, Any]:
    """The options every front-end shares, checked, as they go into the cache key."""
    if not np.isfinite(max_error_mm) or max_error_mm < 0:
        raise ConvertError(f"--max-error {max_error_mm}: expected a distance in mm >= 0")
    if isinstance(influences, bool) or not isinstance(influences, (int, np.integer)) or \
            not 1 <= influences <= MAX_INFLUENCES:
        raise ConvertError(f"--influences {influences}: expected a whole number "
                           f"1..{MAX_INFLUENCES} (skin influences kept per vertex)")
    options = {"max_error_mm": float(max_error_mm), "influences": int(influences),
               "quantise": bool(quantise)}
    if corner_map:  # only when asked, so earlier cache keys stay valid
        options["corner_map"] = True
    return options


def _reduce_clips(clips: list[RawClip], raw: RawScene, options: dict[str, Any],
                  detailed: bool) -> tuple[list[Any], list[dict[str, Any]]]:
    reduced, reports = [], []
    check_work(clips, raw.nodes, options["max_error_mm"])
    tolerances = morphs.weight_tolerances(raw.meshes, options["max_error_mm"])
    rest = np.concatenate([np.zeros(0, np.float32), *(
        m.morph_targets.channel_weights for m in raw.meshes if m.morph_targets is not None)])
    for raw_clip in clips:
        clip, report = reduce_clip(raw_clip, raw.nodes, max_error_mm=options["max_error_mm"],
                                   quantise=options["quantise"])
        if len(tolerances):
            tracks = morphs.weight_tracks(raw_clip.weights, rest, tolerances)
            clip = replace(clip, **tracks)
            report["weight_tracks"] = len(tracks["weight_channel"])
            report["weight_keys"] = len(tracks["weight_values"])
        if detailed:
            # The same clip through the earlier steps alone, to measure each step's effect.
            report["lossless"] = reduce_clip(raw_clip, raw.nodes, max_error_mm=0.0)[1]
            if options["quantise"] and options["max_error_mm"] > 0:
                report["unquantised"] = reduce_clip(raw_clip, raw.nodes,
                                                    max_error_mm=options["max_error_mm"],
                                                    quantise=False)[1]
        reduced.append(clip)
        reports.append(report)
    return reduced, reports


def convert_raw(raw: RawScene, src: Path, dst: Path, *, sha: str, options: dict[str, Any],
                version: str, detailed: bool = False,
                sidecar: tuple[dict[str, dict[str, float]], str] | None = None
                ) -> dict[str, Any]:
    """A ``RawScene`` read from ``src`` (sha256 ``sha``) cut to its influences, its clips
    reduced, the events of its ``sidecar`` (``events.read_sidecar``) put on them, written
    atomically to ``dst`` bound to ``cache_key(sha, options, version)``; returns the report
    dict."""
    key = cache_key(sha, options, version)
    skins = [top_influences(s, options["influences"]) for s in raw.skins]
    try:
        clips, clip_reports = _reduce_clips(raw.clips, raw, options, detailed)
    except (ValueError, ArithmeticError, IndexError) as error:
        raise ConvertError(f"{src}: animation reduction failed: {error}") from None
    if sidecar is not None:
        clips = apply_events(clips, sidecar[0], sidecar_path(src))
    metadata = {
        **{k: v for k, v in raw.metadata.items() if k != "mesh_stats"},
        "source": src.name,
        "source_sha256": sha,
        "converter_version": version,
        "options": options,
        "cache_key": key,
        "warnings": list(raw.warnings),
    }
    meshes = raw.meshes if options.get("corner_map") else [
        replace(m, corner_vertices=None) for m in raw.meshes]
    asset = split_collision_meshes(Asset(
        nodes=raw.nodes, meshes=meshes, skins=skins, clips=clips, metadata=metadata,
        materials=raw.materials, images=raw.images))
    try:
        make_folder(dst.parent)
        write_bound(dst, asset, key)
    except (AssetFormatError, OSError) as error:
        raise ConvertError(f"{src}: cannot write {dst}: {error}") from None
    report = _report(src, dst, raw, skins, options["influences"], clip_reports, detailed)
    report["cached"] = False
    return report


def _report(src: Path, dst: Path, raw: RawScene, skins: list[Skin], influences: int,
            clip_reports: list[dict[str, Any]], detailed: bool) -> dict[str, Any]:
    stats = raw.metadata.get("mesh_stats", [])
    corners = sum(s["corners"] for s in stats)
    vertices = sum(len(m.positions) for m in raw.meshes)
    skin_bytes = {s.mesh: s.influences * _INFLUENCE_BYTES for s in skins}
    corner_bytes = sum(s["corners"] * (_VERTEX_BYTES + skin_bytes.get(i, 0))
                       for i, s in enumerate(stats))
    vertex_bytes = sum(len(m.positions) * (_VERTEX_BYTES + skin_bytes.get(i, 0))
                       for i, m in enumerate(raw.meshes))
    all_influences = sum(s.weights.shape[0] * s.weights.shape[1] for s in raw.skins)
    kept_influences = sum(s.weights.size for s in skins)
    clusters = int(raw.metadata.get("skin_clusters", 0))
    bones = sum(len(s.bones) for s in skins)
    return {
        "source": str(src),
        "output": str(dst),
        "warnings": list(raw.warnings),
        "dedup": {"corners": corners, "vertices": vertices,
                  "bytes_before": corner_bytes, "bytes_after": vertex_bytes},
        "influences": {
            "kept": influences,
            "max_per_vertex": max((int(np.count_nonzero(s.weights, axis=1).max(initial=0))
                                   for s in raw.skins), default=0),
            "stored_widths": [s.influences for s in skins],
            "bytes_before": all_influences * _INFLUENCE_BYTES,
            "bytes_after": kept_influences * _INFLUENCE_BYTES,
            "meshes": [{"mesh": raw.meshes[s.mesh].name, "vertices": len(s.weights),
                        **influence_error_mm(raw, s, k)}
                       for s, k in zip(raw.skins, skins, strict=True)] if detailed else [],
        },
        "inverse_bind": {"clusters": clusters, "bones": bones,
                         # FBX keeps two matrices per cluster (Transform, TransformLink).
                         "bytes_before": clusters * 2 * 64, "bytes_after": bones * 64},
        "clips": clip_reports,
        "size": {"source": src.stat().st_size, "snw": dst.stat().st_size,
                 "raw_trs": sum(r["bytes_raw"] for r in clip_reports)},
        "materials": {"materials": len(raw.materials), "images": len(raw.images),
                      "image_bytes": sum(len(i.data) for i in raw.images)},
        "blend_shapes": {"channels": sum(m.morph_targets.channel_count for m in raw.meshes
                                         if m.morph_targets is not None),
                         "deltas": sum(len(m.morph_targets.vertices) for m in raw.meshes
                                       if m.morph_targets is not None)},
    }
