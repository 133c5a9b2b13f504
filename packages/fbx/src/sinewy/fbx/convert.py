"""FBX -> ``.snw``: read (isolated adapter), cut influences, reduce clips, write atomically.

``convert_file`` converts one file and returns its report; ``convert_batch`` converts many
(a local process pool, or a Dask cluster) with a content-hash cache: an output whose metadata
holds the same ``cache_key`` (source sha256 + options + converter version) is left as it is.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from importlib import metadata as package_metadata
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np
import sinewy.core.assets as asset_format
import sinewy.core.math as core_math
import sinewy.core.skinning as core_skinning
import sinewy.core.tracks as core_tracks
from sinewy.core.assets import Asset, AssetFormatError, Skin, load_asset, write_asset
from sinewy.core.assets.layout import INFLUENCES
from sinewy.core.fileio import write_atomic
from sinewy.core.math import trs_compose, world_matrices
from sinewy.core.skinning import LinearBlendSkin

from .adapter import check_source, read_scene
from .errors import FbxError
from .reduce import reduce_clip
from .scene import RawClip, RawScene, RawSkin
from .worker import IsolatedWorker

#: The source folders whose code decides an output's bytes: the converter, the format and the
#: batch math the reducer and the influence cut run on; and the single core modules it samples
#: tracks and skins vertices with.
DIGESTED_FOLDERS = (Path(__file__).parent, Path(asset_format.__file__).parent,
                    Path(core_math.__file__).parent)
DIGESTED_FILES = (Path(core_tracks.__file__), Path(core_skinning.__file__))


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
#: Bytes of one de-duplicated vertex: position, normal, uv (float32).
_VERTEX_BYTES = (3 + 3 + 2) * 4
#: Bytes of one vertex's skin influences: joints uint16, weights float32.
_INFLUENCE_BYTES = 2 + 4
#: float64 elements of gathered skinning matrices ``influence_error_mm`` holds at once (16 MB).
_PALETTE_BUDGET = 1 << 21


def file_sha256(path: str | os.PathLike[str]) -> str:
    """The hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as data:
        for block in iter(lambda: data.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _options(max_error_mm: float, influences: int, quantise: bool) -> dict[str, Any]:
    if not np.isfinite(max_error_mm) or max_error_mm < 0:
        raise FbxError(f"--max-error {max_error_mm}: expected a distance in mm >= 0")
    if isinstance(influences, bool) or not isinstance(influences, (int, np.integer)) or \
            not 1 <= influences <= MAX_INFLUENCES:
        raise FbxError(f"--influences {influences}: expected a whole number 1..{MAX_INFLUENCES} "
                       "(skin influences kept per vertex)")
    return {"max_error_mm": float(max_error_mm), "influences": int(influences),
            "quantise": bool(quantise)}


def cache_key(source_sha256: str, options: dict[str, Any]) -> str:
    """The key under which an output is valid: input hash, options and converter version."""
    text = json.dumps([source_sha256, options, CONVERTER_VERSION], sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def cached(dst: str | os.PathLike[str], key: str) -> bool:
    """Whether ``dst`` is a readable ``.snw`` written for ``key``."""
    if not Path(dst).is_file():
        return False
    try:
        return load_asset(dst).metadata.get("cache_key") == key
    except (AssetFormatError, OSError, ValueError):
        return False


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
    for raw_clip in clips:
        clip, report = reduce_clip(raw_clip, raw.nodes, max_error_mm=options["max_error_mm"],
                                   quantise=options["quantise"])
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
    detailed: bool = False,
    use_cache: bool = False,
    worker: IsolatedWorker | None = None,
) -> dict[str, Any]:
    """Convert one FBX file to ``dst`` (.snw, written atomically); returns the report dict.

    ``detailed`` also measures each step's effect on its own (extra reduction passes) for
    ``--report``. With ``use_cache``, an up-to-date ``dst`` is kept (``report["cached"]``).
    The FBX is read in a fresh child process, or in ``worker`` (a persistent one, restarted
    when it dies: for many small files). Raises ``FbxError`` (one line naming the file).
    """
    options = _options(max_error_mm, influences, quantise)
    src, dst = Path(check_source(src)), Path(dst)
    try:
        sha = file_sha256(src)
    except OSError as error:
        raise FbxError(f"{src}: cannot read: {error.strerror or error}") from None
    key = cache_key(sha, options)
    if use_cache and cached(dst, key):
        return {"source": str(src), "output": str(dst), "cached": True}
    problem = _output_problem(dst)  # before the work, not after it
    if problem:
        raise FbxError(f"{src}: cannot write {dst}: {problem}")
    raw = read_scene(src, worker=worker)
    skins = [top_influences(s, influences) for s in raw.skins]
    try:
        clips, clip_reports = _reduce_clips(raw.clips, raw, options, detailed)
    except (ValueError, ArithmeticError, IndexError) as error:
        raise FbxError(f"{src}: animation reduction failed: {error}") from None
    metadata = {
        **{k: v for k, v in raw.metadata.items() if k != "mesh_stats"},
        "source": src.name,
        "source_sha256": sha,
        "converter_version": CONVERTER_VERSION,
        "options": options,
        "cache_key": key,
        "warnings": list(raw.warnings),
    }
    asset = Asset(nodes=raw.nodes, meshes=raw.meshes, skins=skins, clips=clips,
                  metadata=metadata)
    try:
        _make_folder(dst.parent)
        write_asset(dst, asset)
    except (AssetFormatError, OSError) as error:
        raise FbxError(f"{src}: cannot write {dst}: {error}") from None
    report = _report(src, dst, raw, skins, options["influences"], clip_reports, detailed)
    report["cached"] = False
    return report


def _output_problem(dst: Path) -> str | None:
    """Why ``dst`` cannot be written (it is a folder, a file is where a folder must be)."""
    return "it is a folder, expected a file" if dst.is_dir() else _folder_problem(dst.parent)


def _folder_problem(folder: Path) -> str | None:
    """Why ``folder`` cannot be made or used: a file where it or a parent must be."""
    for parent in (folder, *folder.parents):
        if parent.exists():
            return None if parent.is_dir() else f"{parent} is a file, expected a folder"
    return None


def _make_folder(folder: Path) -> None:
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
    }
    return report


# ---------------------------------------------------------------------------------- batches


@dataclass(frozen=True)
class Job:
    """One conversion of a batch."""

    src: str
    dst: str


def plan_jobs(inputs: Sequence[str | os.PathLike[str]], out: str | os.PathLike[str]) -> list[Job]:
    """Pair inputs with outputs: a folder's ``*.fbx`` (recursively) mirror into ``out``;
    a single file goes to ``out`` itself when it ends in ``.snw``, else into the folder ``out``."""
    out = Path(out)
    jobs: list[Job] = []
    for item in map(Path, inputs):
        if item.is_dir():
            found = sorted(p for p in item.rglob("*") if p.suffix.lower() == ".fbx"
                           and p.is_file())
            if not found:
                raise FbxError(f"{item}: no .fbx files in this folder")
            jobs += [Job(str(p), str(out / p.relative_to(item).with_suffix(".snw")))
                     for p in found]
        elif len(inputs) == 1 and out.suffix.lower() == ".snw":
            jobs.append(Job(str(item), str(out)))
        else:
            jobs.append(Job(str(item), str(out / item.with_suffix(".snw").name)))
    seen: dict[str, str] = {}
    for job in jobs:
        if job.dst in seen:
            if Path(seen[job.dst]).resolve() == Path(job.src).resolve():
                raise FbxError(f"{job.src}: given twice")
            raise FbxError(f"{job.src}: output {job.dst} would also be written from "
                           f"{seen[job.dst]}")
        seen[job.dst] = job.src
    return jobs


def run_job(job: Job, options: dict[str, Any]) -> dict[str, Any]:
    """Convert one job, catching its error: ``{"source", "output", "error"?, ...report}``.
    Any other exception (a converter bug) is also that file's error, so a batch goes on."""
    try:
        return convert_file(job.src, job.dst, use_cache=True, **options)
    except FbxError as error:
        return {"source": job.src, "output": job.dst, "error": str(error)}
    except Exception as error:
        return {"source": job.src, "output": job.dst,
                "error": f"{job.src}: internal error ({type(error).__name__}: {error}); "
                         "please report it with the file"}


def run_remote_job(job: Job, data: bytes, options: dict[str, Any]) -> tuple[dict[str, Any], bytes]:
    """On a cluster worker, which need not see the client's files: convert the FBX ``data``
    (the bytes of ``job.src``) in a scratch folder; returns the report and the ``.snw`` bytes
    (empty on error), with the job's own paths in both the report and any error."""
    with tempfile.TemporaryDirectory(prefix="sinewy-fbx-") as scratch:
        src = Path(scratch) / Path(job.src).name
        src.write_bytes(data)
        dst = src.with_suffix(".snw")
        result = run_job(Job(str(src), str(dst)), options)
        output = b"" if "error" in result else dst.read_bytes()
    text = json.dumps(result).replace(json.dumps(str(src))[1:-1], json.dumps(job.src)[1:-1])
    text = text.replace(json.dumps(str(dst))[1:-1], json.dumps(job.dst)[1:-1])
    return {**json.loads(text), "converter_version": CONVERTER_VERSION}, output


def _run_on_cluster(scheduler: str, planned: list[Job], options: dict[str, Any],
                    wrap: Callable[[Iterable[Any], int], Iterable[Any]],
                    results: dict[int, dict[str, Any]]) -> None:
    """The Dask path: the client checks the cache and reads each input, a worker converts its
    bytes, the client writes the output atomically. No file system is shared."""
    from distributed import Client
    from distributed import as_completed as dask_completed

    normalised = _options(options["max_error_mm"], options["influences"], options["quantise"])
    try:
        client = Client(scheduler)
    except (OSError, ValueError, TypeError) as error:
        raise FbxError(f"--scheduler {scheduler}: cannot connect: {error}") from None
    with client:
        futures = {}
        for i, job in enumerate(planned):
            try:
                data = Path(job.src).read_bytes()
            except OSError as error:
                results[i] = {"source": job.src, "output": job.dst,
                              "error": f"{job.src}: cannot read: {error.strerror}"}
                continue
            key = cache_key(hashlib.sha256(data).hexdigest(), normalised)
            if cached(job.dst, key):
                results[i] = {"source": job.src, "output": job.dst, "cached": True}
                continue
            futures[client.submit(run_remote_job, job, data, options, pure=False)] = i
        for future in wrap(dask_completed(futures), len(futures)):
            i = futures[future]
            job = planned[i]
            try:
                result, output = future.result()
            except Exception as error:  # the task died on the cluster (worker lost, ...)
                results[i] = {"source": job.src, "output": job.dst,
                              "error": f"{job.src}: cluster task failed: "
                                       f"{type(error).__name__}: {error}"}
                continue
            theirs = result.pop("converter_version", None)
            if output and theirs != CONVERTER_VERSION:
                # Its cache key and bytes differ from this client's: refuse, don't mix.
                result = {"source": job.src, "output": job.dst,
                          "error": f"{job.src}: the cluster worker runs another converter "
                                   f"({theirs}) than this client ({CONVERTER_VERSION}): "
                                   "install the same one on both"}
            elif output:
                try:
                    _make_folder(Path(job.dst).parent)
                    write_atomic(job.dst, output)
                except OSError as error:
                    result = {"source": job.src, "output": job.dst,
                              "error": f"{job.src}: cannot write {job.dst}: "
                                       f"{error.strerror or error}"}
            results[i] = result


def convert_batch(
    inputs: Sequence[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    *,
    jobs: int = 1,
    scheduler: str | None = None,
    progress: Callable[[Iterable[Any], int], Iterable[Any]] | None = None,
    **options: Any,
) -> list[dict[str, Any]]:
    """Convert files and folders into ``out``; returns one result per file, in plan order.

    Locally with a process pool of ``jobs`` workers (1: in this process); with ``scheduler``
    (a Dask distributed address) on that cluster, whose workers get the inputs' bytes and send
    back the outputs' (no shared file system needed). ``progress(iterable, total)`` wraps the
    stream of finished results (e.g. tqdm). Failures are results with an ``"error"`` line.
    """
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise FbxError(f"-j {jobs}: expected a whole number >= 1 (local worker processes)")
    planned = plan_jobs(inputs, out)
    options = {**options, **_options(options.get("max_error_mm", 0.1),
                                     options.get("influences", 4), options.get("quantise", True))}
    wrap = progress or (lambda items, total: items)
    results: dict[int, dict[str, Any]] = {}
    if scheduler is not None:
        _run_on_cluster(scheduler, planned, options, wrap, results)
    elif jobs > 1 and len(planned) > 1:
        with ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as pool:
            futures = {pool.submit(run_job, job, options): i for i, job in enumerate(planned)}
            for future in wrap(as_completed(futures), len(futures)):
                i = futures[future]
                try:
                    results[i] = future.result()
                except Exception as error:  # the process died (BrokenProcessPool, ...)
                    results[i] = {"source": planned[i].src, "output": planned[i].dst,
                                  "error": f"{planned[i].src}: worker process failed: "
                                           f"{type(error).__name__}: {error}"}
    else:
        for i, job in enumerate(wrap(planned, len(planned))):
            results[i] = run_job(job, options)
    return [results[i] for i in range(len(planned))]
