"""Texture images for the ``.snw``: found beside the FBX (or embedded in it), checked by
decoding them with Pillow, kept as their PNG or JPEG bytes (other formats become PNG)."""

from __future__ import annotations

import io
import warnings
from pathlib import Path, PureWindowsPath

import numpy as np
from PIL import Image
from sinewy.core.assets import ImageData

#: The largest image side the format takes.
MAX_SIDE = 65536
_KEPT = {"PNG", "JPEG"}


def candidates(fbx: Path, filename: str, relative: str, absolute: str) -> list[Path]:
    """Where a texture file may be, in order: the relative name beside the FBX (also with
    Windows separators), the name ufbx resolved, the absolute name as written, and the bare
    file name beside the FBX."""
    folder = fbx.parent
    names = [folder / PureWindowsPath(relative).as_posix() if relative else None,
             Path(filename) if filename else None,
             Path(PureWindowsPath(absolute).as_posix()) if absolute else None]
    names += [folder / PureWindowsPath(name).name for name in (relative, absolute, filename)
              if name]
    found: list[Path] = []
    for path in names:
        if path is not None and path not in found:
            found.append(path)
    return found


def read_texture(paths: list[Path]) -> tuple[bytes, Path] | None:
    """The bytes and path of the first of ``paths`` that is a readable regular file."""
    for path in paths:
        try:
            if path.is_file():
                return path.read_bytes(), path
        except OSError:
            continue
    return None


def image_data(name: str, data: bytes) -> ImageData:
    """``data`` checked by decoding it fully; PNG and JPEG are kept as they are, any other
    format Pillow reads is stored as PNG. Raises ``ValueError`` saying what is wrong."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(io.BytesIO(data)) as image:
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
