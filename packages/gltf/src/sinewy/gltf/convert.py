"""glTF/GLB -> ``.snw``: read the file (in process: the reader is numpy over the file's own
bytes, no native code to isolate), then the offline pipeline's shared back half
(``sinewy.fbx.convert.convert_raw``: influence cut, key reduction, bound atomic write).

``CONVERTER_VERSION`` covers this front-end's code and the shared pipeline's, so a change of
either invalidates cached outputs.
"""

from __future__ import annotations

import hashlib
import os
from importlib import metadata as package_metadata
from pathlib import Path
from typing import Any

from sinewy.fbx import convert as pipeline
from sinewy.fbx.events import read_sidecar

from .document import Document
from .errors import GltfError
from .extraction import check_source, read_scene


def _code_digest() -> str:
    digest = hashlib.sha256(pipeline.CONVERTER_VERSION.encode())
    for source in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(source.name.encode() + b"\0" + source.read_bytes())
    return digest.hexdigest()[:12]


CONVERTER_VERSION = f"sinewy-gltf {package_metadata.version('sinewy-gltf')} ({_code_digest()})"


def source_sha256(path: Path) -> str:
    """The sha256 that binds an output to its source: the file's bytes, and for a ``.gltf``
    also every file its buffers and images name (a changed ``.bin`` or texture is a changed
    source)."""
    try:
        digest = pipeline.file_sha256(path)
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
    report dict. Options as ``sinewy.fbx.convert_file``'s; ``scene`` picks a scene other than
    the file's default. Raises ``GltfError`` (one line naming the file and the field); nothing
    is written then."""
    options = pipeline._options(max_error_mm, influences, quantise, corner_map)
    if scene is not None:
        options["scene"] = int(scene)
    src, dst = check_source(src), Path(dst)
    sidecar = read_sidecar(src)
    if sidecar is not None:  # editing the events converts again
        options["events_sha256"] = sidecar[1]
    sha = source_sha256(src)
    if use_cache and pipeline.output_problem(dst, sha, options, CONVERTER_VERSION) is None:
        return {"source": str(src), "output": str(dst), "cached": True}
    problem = pipeline.unwritable(dst)
    if problem:
        raise GltfError(f"{src}: cannot write {dst}: {problem}")
    raw = read_scene(src, scene=scene)
    return pipeline.convert_raw(raw, src, dst, sha=sha, options=options,
                                version=CONVERTER_VERSION, detailed=detailed, sidecar=sidecar)
