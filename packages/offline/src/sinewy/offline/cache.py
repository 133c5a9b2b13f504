"""The cache and its content digest: every output is bound to what made it.

An output's metadata holds the ``cache_key`` (source sha256 + options + converter version, a
front-end's own) and a ``content_digest`` of that key with the crc32 of every other section, so
``output_problem`` can tell an intact output of this source, these options and this converter
from anything else (an edited file, a truncated one, another asset carrying the right key).
``write_bound`` writes such an output atomically.
"""

from __future__ import annotations

import hashlib
import json
import os
import reprlib
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from sinewy.core.assets import (
    Asset,
    AssetFormatError,
    SectionInfo,
    load_asset,
    read_sections,
    write_asset,
)
from sinewy.core.assets.layout import Kind


def file_sha256(path: str | os.PathLike[str]) -> str:
    """The hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as data:
        for block in iter(lambda: data.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def cache_key(source_sha256: str, options: dict[str, Any], version: str) -> str:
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
                   options: dict[str, Any], version: str) -> str | None:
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


def write_bound(dst: Path, asset: Asset, key: str) -> None:
    """Write ``asset`` atomically with the ``content_digest`` of its sections in its metadata
    (they do not depend on the metadata: a first encoding in a scratch file gives their crc32)."""
    with tempfile.TemporaryDirectory(prefix="sinewy-offline-") as scratch:
        unbound = Path(scratch) / "unbound.snw"
        write_asset(unbound, asset)
        asset.metadata["content_digest"] = content_digest(key, read_sections(unbound,
                                                                             verify=False))
    write_asset(dst, asset)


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
