"""FBX -> ``.snw``: read (isolated adapter), cut influences, reduce clips, write atomically.

``convert_file`` converts one file and returns its report (``batch.convert_batch`` converts
many). Every output is bound to what made it: its metadata holds the ``cache_key`` (source
sha256 + options + converter version) and a ``content_digest`` of that key with the crc32 of
every other section, so ``output_problem`` can tell an intact output of this source, these
options and this converter from anything else (an edited file, a truncated one, another
asset carrying the right key).
"""

from __future__ import annotations

import hashlib
import json
import os
import reprlib
import tempfile
from collections.abc import Sequence
from dataclasses import replace
from importlib import metadata as package_metadata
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
from sinewy.core.assets import (
    Asset,
    AssetFormatError,
    SectionInfo,
    Skin,
    load_asset,
    read_sections,
    write_asset,
)
from sinewy.core.assets.collision import split_collision_meshes
from sinewy.core.assets.layout import INFLUENCES, Kind
from sinewy.core.math import trs_compose, world_matrices
from sinewy.core.skinning import LinearBlendSkin

from . import morphs
from . import reduce as reduction
from .adapter import check_source, read_scene
from .errors import FbxError
from .events import apply_events, read_sidecar, sidecar_path
from .reduce import check_work, reduce_clip
from .scene import RawClip, RawScene, RawSkin
from .worker import IsolatedWorker

#: The source folders whose code decides an output's bytes: the converter (its adapter and its
#: reducer), the format and the batch math the reducer and the influence cut run on; and the
#: single core modules it samples tracks, skins vertices and finds texture files with.
DIGESTED_FOLDERS = (Path(__file__).parent, Path(__file__).parent / "adapter",
                    Path(reduction.__file__).parent,
                    Path(asset_format.__file__).parent, Path(core_math.__file__).parent)
# (core.blas: the BLAS thread count can move the last bit of the reduction's products)
DIGESTED_FILES = (Path(core_tracks.__file__), Path(core_skinning.__file__),
                  Path(core_paths.__file__), Path(core_blas.__file__), Path(core_bvh.__file__))


def _code_digest() -> str:
    """A digest of the source in ``DIGESTED_FOLDERS`` and ``DIGESTED_FILES``, so that any change
    of the code that writes an asset changes ``CONVERTER_VERSION`` (and so invalidates cached
    outputs)."""
    digest = hashlib.sha256()
    sources = [s for folder in DIGESTED_FOLDERS for s in sorted(folder.glob("*.py"))]
    for source in (*sources, *DIGESTED_FILES):
        digest.update(source.name.encode() + b"\0" + source.read_bytes())
    return digest.hexdigest()[:12]


CONVERTER_VERSION = (f"sinewy-fbx {package_metadata.version('sinewy-fbx')} "
                     f"ufbx {package_metadata.version('ufbx')} ({_code_digest()})")
#: Most skin influences per vertex the converter keeps (``--influences``).
MAX_INFLUENCES = max(INFLUENCES)
#: Bytes of one stored vertex: position float32 x3, octahedral normal and uv 2 x 16 bits each.
_VERTEX_BYTES = 3 * 4 + 2 * 2 + 2 * 2
#: Bytes of one vertex's skin influence: joint uint16, weight unorm16.
_INFLUENCE_BYTES = 2 + 2
#: float64 elements of gathered skinning matrices ``influence_error_mm`` holds at once (16 MB).
_PALETTE_BUDGET = 1 << 21


def file_sha256(path: str | os.PathLike[str]) -> str:
    """The hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as data:
        for block in iter(lambda: data.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _options(max_error_mm: float, influences: int, quantise: bool,
             corner_map: bool = False) -> dict[str, Any]:
    if not np.isfinite(max_error_mm) or max_error_mm < 0:
        raise FbxError(f"--max-error {max_error_mm}: expected a distance in mm >= 0")
    if isinstance(influences, bool) or not isinstance(influences, (int, np.integer)) or \
            not 1 <= influences <= MAX_INFLUENCES:
        raise FbxError(f"--influences {influences}: expected a whole number 1..{MAX_INFLUENCES} "
                       "(skin influences kept per vertex)")
    options = {"max_error_mm": float(max_error_mm), "influences": int(influences),
               "quantise": bool(quantise)}
    if corner_map:  # only when asked, so earlier cache keys stay valid
        options["corner_map"] = True
    return options


def cache_key(source_sha256: str, options: dict[str, Any],
              version: str = CONVERTER_VERSION) -> str:
    """The key under which an output is valid: input hash, options and converter version (a
    front-end's own)."""
    text = json.dumps([source_sha256, options, version], sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def content_digest(key: str, sections: Sequence[SectionInfo]) -> str:
    """The digest that binds an output's content to its ``cache_key``: sha256 of the key and
    the kind, owner, count, size and crc32 of every section but the metadata (which holds it)."""
    rows = sorted((int(s.kind), s.owner, s.count, s.size, s.crc32) for s in sections
                  if s.kind != Kind.METADATA)
    return hashlib.sha256(json.dumps([key, rows]).encode()).hexdigest()


def output_problem(path: str | os.PathLike[str], source_sha256: str,
                   options: dict[str, Any], version: str = CONVERTER_VERSION) -> str | None:
    """Why ``path`` is not this converter's (``version``'s) intact output of a source with that
    sha256 and these options (None: it is). Every section's crc32 is checked, then the
    metadata."""
    key = cache_key(source_sha256, options, version)
    try:
        sections = read_sections(path)
        metadata = load_asset(path, verify=False).metadata
    except (AssetFormatError, OSError, ValueError) as error:
        return str(error)
    expected = {"source_sha256": source_sha256, "options": options,
                "converter_version": version, "cache_key": key,
                "content_digest": content_digest(key, sections)}
    for field, value in expected.items():
        if metadata.get(field) != value:
            return (f"metadata {field!r} is {reprlib.repr(metadata.get(field))}, expected "
                    f"{reprlib.repr(value)}")
    return None


def _write_bound(dst: Path, asset: Asset, key: str) -> None:
    """Write ``asset`` atomically with the ``content_digest`` of its sections in its metadata
    (they do not depend on the metadata: a first encoding in a scratch file gives their crc32)."""
    with tempfile.TemporaryDirectory(prefix="sinewy-fbx-") as scratch:
        unbound = Path(scratch) / "unbound.snw"
        write_asset(unbound, asset)
        asset.metadata["content_digest"] = content_digest(key, read_sections(unbound,
                                                                             verify=False))
    write_asset(dst, asset)


# ---------------------------------------------------------------------------------- skins


def stored_width(kept: int) -> int:
    """The ``.snw`` influence width (4 or 8) for a skin keeping ``kept`` influences per vertex."""
    return next(width for width in INFLUENCES if kept <= width)


def top_influences(skin: RawSkin, count: int) -> Skin:
    """Keep the ``count`` largest influences per vertex (renormalised), padded with zero weights
    to the stored width: 4, or 8 where more than 4 are kept (``count`` > 4 and the skin has
    vertices with more than 4 influences)."""
    used = int(np.count_nonzero(skin.weights, axis=1).max(initial=1))
    keep = min(count, used)
    weights = skin.weights[:, :keep].astype(np.float64)
    totals = weights.sum(axis=1, keepdims=True)
    weights = weights / np.where(totals > 0, totals, 1.0)
    width = stored_width(keep)
    joints = np.zeros((len(weights), width), dtype=np.uint16)
    padded = np.zeros((len(weights), width), dtype=np.float32)
    joints[:, :keep] = np.where(weights > 0, skin.joints[:, :keep], 0)
    padded[:, :keep] = weights
    return Skin(mesh=skin.mesh, joints=joints, weights=padded, bones=skin.bones,
                inverse_bind=skin.inverse_bind)


def influence_error_mm(raw: RawScene, skin: RawSkin, kept: Skin) -> dict[str, float]:
    """Largest vertex displacement (mm) that the influence cut costs, at rest and over clips."""
    cut = np.flatnonzero(np.count_nonzero(skin.weights, axis=1) > np.count_nonzero(
        kept.weights, axis=1))
    result = {"vertices_cut": len(cut), "rest_mm": 0.0, "clips_mm": 0.0}
    if not len(cut):
        return result
    positions = raw.meshes[skin.mesh].positions[cut]
    full_skin, top_skin = (LinearBlendSkin(each.joints[cut], each.weights[cut], positions,
                                           dtype=np.float64) for each in (skin, kept))
    nodes = raw.nodes
    poses = {"rest_mm": [(nodes.translation[None], nodes.rotation[None], nodes.scale[None])],
             "clips_mm": [(c.translation, c.rotation, c.scale) for c in raw.clips]}
    inverse_bind = skin.inverse_bind.astype(np.float64)
    # Frames a part at a time: the gathered palette of a part is F x cut x M matrices.
    part = max(1, _PALETTE_BUDGET // (len(cut) * skin.weights.shape[1] * 16))
    for name, frames in poses.items():
        for t, r, s in frames:
            for first in range(0, len(t), part):
                parts = slice(first, first + part)
                world = world_matrices(trs_compose(t[parts], r[parts], s[parts]).astype(np.float64),
                                       nodes.parents, nodes.levels)
                palette = world[:, skin.bones] @ inverse_bind
                full, top = full_skin.skin(palette), top_skin.skin(palette)
                gap = float(np.linalg.norm(full - top, axis=-1).max()) * 1000.0
                result[name] = max(result[name], gap)
    return result


# ---------------------------------------------------------------------------------- clips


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


# ---------------------------------------------------------------------------------- files


def convert_file(
    src: str | os.PathLike[str],
    dst: str | os.PathLike[str],
    *,
    max_error_mm: float = 0.1,
    influences: int = 4,
    quantise: bool = True,
    corner_map: bool = False,
    detailed: bool = False,
    use_cache: bool = False,
    worker: IsolatedWorker | None = None,
    texture_dir: str | os.PathLike[str] | None = None,
) -> dict[str, Any]:
    """Convert one FBX file to ``dst`` (.snw, written atomically); returns the report dict.

    ``corner_map`` stores each mesh's source-corner map (``Mesh.corner_vertices``, for
    checking against the authoring tool; left out by default). ``detailed`` also measures each
    step's effect on its own (extra reduction passes) for ``--report``. With ``use_cache``,
    an up-to-date ``dst`` is kept (``report["cached"]``). The FBX is read in a fresh child
    process, or in ``worker`` (a persistent one, restarted when it dies: for many small
    files). Texture files are read only from inside the FBX's folder, or ``texture_dir``.
    Raises ``FbxError`` (one line naming the file).
    """
    core_blas.pin_blas_threads()  # the key reduction's small products
    options = _options(max_error_mm, influences, quantise, corner_map)
    src, dst = Path(check_source(src)), Path(dst)
    sidecar = read_sidecar(src)
    if sidecar is not None:  # editing the events converts again
        options["events_sha256"] = sidecar[1]
    texture_dirs = () if texture_dir is None else (str(Path(texture_dir).resolve()),)
    if texture_dirs:  # in the key (it changes the output), relative to the source
        options["texture_dir"] = os.path.relpath(texture_dirs[0], src.parent.resolve())
    try:
        sha = file_sha256(src)
    except OSError as error:
        raise FbxError(f"{src}: cannot read: {error.strerror or error}") from None
    if use_cache and output_problem(dst, sha, options) is None:
        return {"source": str(src), "output": str(dst), "cached": True}
    problem = unwritable(dst)  # before the work, not after it
    if problem:
        raise FbxError(f"{src}: cannot write {dst}: {problem}")
    raw = read_scene(src, worker=worker, texture_dirs=texture_dirs)
    return convert_raw(raw, src, dst, sha=sha, options=options, version=CONVERTER_VERSION,
                       detailed=detailed, sidecar=sidecar)


def convert_raw(raw: RawScene, src: Path, dst: Path, *, sha: str, options: dict[str, Any],
                version: str, detailed: bool = False,
                sidecar: tuple[dict[str, dict[str, float]], str] | None = None
                ) -> dict[str, Any]:
    """The shared back half of every front-end: a ``RawScene`` read from ``src`` (sha256
    ``sha``) cut to its influences, its clips reduced, the events of its ``sidecar``
    (``events.read_sidecar``) put on them, written atomically to ``dst`` bound to
    ``cache_key(sha, options, version)``; returns the report dict."""
    key = cache_key(sha, options, version)
    skins = [top_influences(s, options["influences"]) for s in raw.skins]
    try:
        clips, clip_reports = _reduce_clips(raw.clips, raw, options, detailed)
    except (ValueError, ArithmeticError, IndexError) as error:
        raise FbxError(f"{src}: animation reduction failed: {error}") from None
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
        _write_bound(dst, asset, key)
    except (AssetFormatError, OSError) as error:
        raise FbxError(f"{src}: cannot write {dst}: {error}") from None
    report = _report(src, dst, raw, skins, options["influences"], clip_reports, detailed)
    report["cached"] = False
    return report


def unwritable(dst: Path) -> str | None:
    """Why ``dst`` cannot be written (it is a folder, a file is where a folder must be)."""
    return "it is a folder, expected a file" if dst.is_dir() else _folder_problem(dst.parent)


def _folder_problem(folder: Path) -> str | None:
    """Why ``folder`` cannot be made or used: a file where it or a parent must be."""
    for parent in (folder, *folder.parents):
        if parent.exists():
            return None if parent.is_dir() else f"{parent} is a file, expected a folder"
    return None


def make_folder(folder: Path) -> None:
    """Make ``folder`` and its parents; a file in the way is named, not an errno."""
    problem = _folder_problem(folder)
    if problem:
        raise NotADirectoryError(problem)
    folder.mkdir(parents=True, exist_ok=True)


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
    report: dict[str, Any] = {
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
        "size": {"fbx": src.stat().st_size, "snw": dst.stat().st_size,
                 "raw_trs": sum(r["bytes_raw"] for r in clip_reports)},
        "materials": {"materials": len(raw.materials), "images": len(raw.images),
                      "image_bytes": sum(len(i.data) for i in raw.images)},
        "blend_shapes": {"channels": sum(m.morph_targets.channel_count for m in raw.meshes
                                         if m.morph_targets is not None),
                         "deltas": sum(len(m.morph_targets.vertices) for m in raw.meshes
                                       if m.morph_targets is not None)},
    }
    return report
