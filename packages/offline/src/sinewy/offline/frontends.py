"""The front-ends of the pipeline (as ozz's fbx2ozz and gltf2ozz over its offline library),
found through the ``sinewy.frontends`` entry points: each is a ``Frontend`` naming the file
extensions it reads, its converter version and its ``convert_file``. The pipeline imports no
front-end; a front-end that is not installed is named in the error of a file that needs it.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

from .errors import ConvertError
from .scene import RawScene

#: The entry-point group a front-end distribution registers its ``Frontend`` in.
ENTRY_POINTS = "sinewy.frontends"
#: The keyword options every front-end's ``convert_file`` takes.
SHARED_OPTIONS = frozenset({"max_error_mm", "influences", "quantise", "corner_map", "detailed",
                            "use_cache"})
#: The distribution to install for a known extension whose front-end is absent (a hint only:
#: the installed front-ends' own ``suffixes`` decide).
HINTS = {".fbx": "sinewy-fbx", ".glb": "sinewy-gltf", ".gltf": "sinewy-gltf"}


@dataclass(frozen=True)
class Frontend:
    """One front-end: ``convert_file(src, dst, **options)`` returns the report (its own
    ``options`` beside ``SHARED_OPTIONS``: ``worker`` where it reads in a child process,
    ``scene``, ``texture_dir``); ``read_scene(path, **options)`` the ``RawScene`` (``worker``
    and ``scene`` among its ``options``); ``check_source(path)`` raises its error when
    ``path`` is not a file to read. ``portable``: the file's own bytes are its whole source, so
    a remote worker can convert it from them (a ``.gltf`` names other files)."""

    name: str
    distribution: str
    suffixes: tuple[str, ...]
    version: str
    convert_file: Callable[..., dict[str, Any]]
    read_scene: Callable[..., RawScene]
    check_source: Callable[[str | os.PathLike[str]], Any]
    options: tuple[str, ...] = ()
    portable: bool = True

    def accepted(self, settings: dict[str, Any], read: bool = False) -> dict[str, Any]:
        """The ``settings`` this front-end's ``convert_file`` (``read``: ``read_scene``)
        takes."""
        keys = set(self.options) & {"worker", "scene"} if read else \
            SHARED_OPTIONS | set(self.options)
        return {k: v for k, v in settings.items() if k in keys}


@functools.cache
def installed() -> dict[str, Frontend]:
    """Every installed front-end by name."""
    found = {}
    for entry in metadata.entry_points(group=ENTRY_POINTS):
        frontend = entry.load()
        if not isinstance(frontend, Frontend):
            raise ConvertError(f"entry point {entry.name} = {entry.value} in {ENTRY_POINTS}: "
                               f"expected a sinewy.offline.Frontend, got {type(frontend)}")
        found[frontend.name] = frontend
    return dict(sorted(found.items()))


def suffixes(allowed: Iterable[Frontend] | None = None) -> tuple[str, ...]:
    """The extensions the ``allowed`` front-ends (default: every installed one) read."""
    chosen = installed().values() if allowed is None else allowed
    return tuple(s for frontend in chosen for s in frontend.suffixes)


def frontend_for(path: str | os.PathLike[str], allowed: Iterable[Frontend] | None = None
                 ) -> Frontend:
    """The front-end that reads ``path`` by its extension, among ``allowed`` (default: every
    installed one); a lone allowed front-end reads a file of any name (its own command)."""
    chosen = list(installed().values() if allowed is None else allowed)
    suffix = Path(path).suffix.lower()
    for frontend in chosen:
        if suffix in frontend.suffixes:
            return frontend
    if allowed is not None and len(chosen) == 1:
        return chosen[0]
    if suffix in HINTS and suffix not in suffixes():
        raise ConvertError(f"{path}: converting a {suffix} file needs {HINTS[suffix]}, which is "
                           f"not installed (pip install {HINTS[suffix]})")
    raise ConvertError(f"{path}: extension {suffix or '(none)'!r}, expected one of "
                       f"{', '.join(suffixes(chosen)) or '(no front-end installed)'}")
