"""Texture images for the ``.snw``: embedded in the FBX, or files inside the FBX's folder (or a
texture folder given explicitly), checked by decoding them with Pillow, kept as their PNG or
JPEG bytes (other formats become PNG). Names in an FBX are untrusted: one that leaves its
folder is never read."""

from __future__ import annotations

import io
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image
from sinewy.core.assets import MAX_IMAGE_PIXELS, ImageData
from sinewy.core.paths import OutsideFolderError, read_inside

#: The largest image side the format takes.
MAX_SIDE = 65536
#: The largest texture file read (checked from its size before reading).
MAX_BYTES = 256 << 20
_KEPT = {"PNG", "JPEG"}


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


def image_data(name: str, data: bytes) -> ImageData:
    """``data`` checked by decoding it fully; PNG and JPEG are kept as they are, any other
    format Pillow reads is stored as PNG. Raises ``ValueError`` saying what is wrong."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(io.BytesIO(data)) as image:
                if image.size[0] * image.size[1] > MAX_IMAGE_PIXELS:  # before decoding
                    raise Image.DecompressionBombError(
                        f"{image.size[0]}x{image.size[1]} pixels, more than the "
                        f"{MAX_IMAGE_PIXELS} pixels an image may have")
                image.load()
                size, kind = image.size, image.format
                if kind not in _KEPT:
                    out = io.BytesIO()
                    image.save(out, format="PNG")
                    data = out.getvalue()
    except (OSError, ValueError, SyntaxError, Image.DecompressionBombError,
            Image.DecompressionBombWarning) as error:
        raise ValueError(f"not a readable image ({type(error).__name__}: {error})") from None
    width, height = size
    if not (0 < width <= MAX_SIDE and 0 < height <= MAX_SIDE):
        raise ValueError(f"{width}x{height} pixels, expected 1..{MAX_SIDE} each way")
    return ImageData(name, np.frombuffer(data, np.uint8), width, height)
