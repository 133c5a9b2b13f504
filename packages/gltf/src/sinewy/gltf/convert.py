"""glTF/GLB -> ``.snw``: read the file (in process: the reader is numpy over the file's own
bytes, no native code to isolate), then the offline pipeline's shared back half
(``sinewy.offline.convert.convert_raw``: influence cut, key reduction, bound atomic write).

``CONVERTER_VERSION`` covers this front-end's code and the shared pipeline's, so a change of
either invalidates cached outputs; ``FRONTEND`` is what ``sinewy convert`` finds through the
``sinewy.frontends`` entry point.
"""

from __future__ import annotations

import hashlib
import os
from importlib import metadata as package_metadata
from pathlib import Path
from typing import Any

from sinewy.offline import convert as pipeline
from sinewy.offline.cache import file_sha256, output_problem, unwritable
from sinewy.offline.events import read_sidecar
from sinewy.offline.frontends import Frontend

from .document import Document
from .errors import GltfError
from .extraction import check_source, read_scene

#: The source folders whose code decides an output's bytes: the shared pipeline's and this
#: front-end's.
DIGESTED_FOLDERS = (*pipeline.DIGESTED_FOLDERS, Path(__file__).parent)
CONVERTER_VERSION = (f"sinewy-gltf {package_metadata.version('sinewy-gltf')} "
                     f"({pipeline.code_digest(DIGESTED_FOLDERS[-1:])})")


def source_sha256(path: Path) -> str:
    """The sha256 that binds an output to its source: the file's bytes, and for a ``.gltf``
    also every file its buffers and images name (a changed ``.bin`` or texture is a changed
    source)."""
    try:
        digest = file_sha256(path)
    except OSError as error:
        raise GltfError(f"{path}: cannot read: {error.strerror or error}") from None
    if path.suffix.lower() != ".gltf":
        return digest
    doc = Document.read(path)
    combined = hashlib.sha256(digest.encode())
    for key in ("buffers", "images"):
        for index, item in enumerate(doc.items(key)):
            uri = item.get("uri") if isinstance(item, dict) else None
            if isinstance(uri, str) and not uri.startswith("data:"):
                combined.update(hashlib.sha256(
                    doc.uri_bytes(uri, f"{key}[{index}].uri")).digest())
    return combined.hexdigest()


def convert_file(src: str | os.PathLike[str], dst: str | os.PathLike[str], *,
                 max_error_mm: float = 0.1, influences: int = 4, quantise: bool = True,
                 corner_map: bool = False, detailed: bool = False, use_cache: bool = False,
                 scene: int | None = None) -> dict[str, Any]:
    """Convert one ``.glb``/``.gltf`` file to ``dst`` (.snw, written atomically); returns the
    report dict. The shared options are every front-end's (docs/offline.md); ``scene`` picks a
    scene other than the file's default. Raises ``GltfError`` (one line naming the file and the
    field); nothing is written then."""
    options = pipeline.check_options(max_error_mm, influences, quantise, corner_map)
    if scene is not None:
        options["scene"] = int(scene)
    src, dst = check_source(src), Path(dst)
    sidecar = read_sidecar(src)
    if sidecar is not None:  # editing the events converts again
        options["events_sha256"] = sidecar[1]
    sha = source_sha256(src)
    if use_cache and output_problem(dst, sha, options, CONVERTER_VERSION) is None:
        return {"source": str(src), "output": str(dst), "cached": True}
    problem = unwritable(dst)
    if problem:
        raise GltfError(f"{src}: cannot write {dst}: {problem}")
    raw = read_scene(src, scene=scene)
    return pipeline.convert_raw(raw, src, dst, sha=sha, options=options,
                                version=CONVERTER_VERSION, detailed=detailed, sidecar=sidecar)


FRONTEND = Frontend(name="gltf", distribution="sinewy-gltf", suffixes=(".glb", ".gltf"),
                    version=CONVERTER_VERSION, convert_file=convert_file, read_scene=read_scene,
                    check_source=check_source, options=("scene",), portable=False)
