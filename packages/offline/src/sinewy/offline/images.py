"""Texture images for the ``.snw``: checked by decoding them with Pillow, kept as their PNG or
JPEG bytes (other formats become PNG), whichever front-end found them."""

from __future__ import annotations

import io
import warnings

import numpy as np
from PIL import Image
from sinewy.core.assets import MAX_IMAGE_PIXELS, ImageData

#: The largest image side the format takes.
MAX_SIDE = 65536
_KEPT = {"PNG", "JPEG"}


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
