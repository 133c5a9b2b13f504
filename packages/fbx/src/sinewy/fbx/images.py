"""Texture files of an FBX: found inside the FBX's folder (or a texture folder given
explicitly) by the names the FBX writes, then checked by ``sinewy.offline.images.image_data``.
Names in an FBX are untrusted: one that leaves its folder is never read."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from sinewy.core.paths import OutsideFolderError, read_inside

#: The largest texture file read (checked from its size before reading).
MAX_BYTES = 256 << 20


def texture_names(relative: str, filename: str, absolute: str) -> list[str]:
    """The names to look for in each texture folder, in order: the relative name as written
    (``\\`` or ``/`` separators), then the bare file name of each name. An absolute name is
    only ever used by its bare name (``read_inside`` refuses names that leave the folder)."""
    names = [name.replace("\\", "/") for name in (relative, filename, absolute) if name]
    found: list[str] = []
    for name in [n for n in names if not absolute_name(n)] + [n.rsplit("/", 1)[-1] for n in names]:
        if name and name not in found:
            found.append(name)
    return found


def absolute_name(name: str) -> bool:
    """Whether a file name as an FBX writes it is absolute (POSIX, or Windows with a drive)."""
    name = name.replace("\\", "/")
    return name.startswith("/") or (len(name) > 1 and name[1] == ":")


def read_texture(folders: Sequence[Path], names: Sequence[str]) -> tuple[bytes, str] | str:
    """The bytes and name of the first of ``names`` found as a regular file of at most
    ``MAX_BYTES`` inside one of ``folders`` (tried in order); else why none was read, naming
    the names only as written (never an absolute path, nor whether a file outside exists)."""
    problems: list[str] = []
    for name in names:
        for folder in folders:
            try:
                return read_inside(folder, name, max_bytes=MAX_BYTES, what="texture"), name
            except FileNotFoundError:
                continue
            except (OutsideFolderError, OSError) as error:
                problems.append(str(error).removeprefix(f"[Errno {error.errno}] ")
                                if isinstance(error, OSError) and error.errno else str(error))
                break
    return "; ".join(dict.fromkeys(problems)) if problems else (
        f"not found (looked for {', '.join(map(repr, names)) or 'no name'})")
