"""FBX -> ``.snw``: read the file with the isolated ufbx adapter, then the offline pipeline's
shared back half (``sinewy.offline.convert.convert_raw``: influence cut, key reduction, bound
atomic write).

``convert_file`` converts one file and returns its report (``sinewy.offline.batch`` converts
many). ``CONVERTER_VERSION`` covers this front-end's code and the shared pipeline's, so a
change of either invalidates cached outputs; ``FRONTEND`` is what ``sinewy convert`` finds
through the ``sinewy.frontends`` entry point.
"""

from __future__ import annotations

import os
from importlib import metadata as package_metadata
from pathlib import Path
from typing import Any

import sinewy.core.blas as core_blas
from sinewy.offline import convert as pipeline
from sinewy.offline.cache import file_sha256, output_problem, unwritable
from sinewy.offline.events import read_sidecar
from sinewy.offline.frontends import Frontend
from sinewy.offline.worker import IsolatedWorker

from .adapter import check_source, read_scene
from .errors import FbxError

_OWN_FOLDERS = (Path(__file__).parent, Path(__file__).parent / "adapter")
#: The source folders and files whose code decides an output's bytes: the shared pipeline's,
#: this front-end and its adapter.
DIGESTED_FOLDERS = (*pipeline.DIGESTED_FOLDERS, *_OWN_FOLDERS)
DIGESTED_FILES = pipeline.DIGESTED_FILES
CONVERTER_VERSION = (f"sinewy-fbx {package_metadata.version('sinewy-fbx')} "
                     f"ufbx {package_metadata.version('ufbx')} "
                     f"({pipeline.code_digest(_OWN_FOLDERS)})")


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
    options = pipeline.check_options(max_error_mm, influences, quantise, corner_map)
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
    if use_cache and output_problem(dst, sha, options, CONVERTER_VERSION) is None:
        return {"source": str(src), "output": str(dst), "cached": True}
    problem = unwritable(dst)  # before the work, not after it
    if problem:
        raise FbxError(f"{src}: cannot write {dst}: {problem}")
    raw = read_scene(src, worker=worker, texture_dirs=texture_dirs)
    return pipeline.convert_raw(raw, src, dst, sha=sha, options=options,
                                version=CONVERTER_VERSION, detailed=detailed, sidecar=sidecar)


FRONTEND = Frontend(name="fbx", distribution="sinewy-fbx", suffixes=(".fbx",),
                    version=CONVERTER_VERSION, convert_file=convert_file, read_scene=read_scene,
                    check_source=check_source, options=("worker", "texture_dir"))
