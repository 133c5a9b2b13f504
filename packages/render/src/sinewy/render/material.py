"""Textures (images loaded by Pillow) and materials (colour, texture, emissive, metallic and
roughness of a surface).

The lit path works on display (sRGB-encoded) values, as images are stored: a texture is sampled
as its pixels are, and ``Material.from_data`` encodes an asset's linear colours to sRGB.
"""

from __future__ import annotations

import io
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import moderngl
import numpy as np
from PIL import Image, UnidentifiedImageError
from sinewy.core.app import App, resolve_path
from sinewy.core.assets.model import MAX_IMAGE_PIXELS
from sinewy.core.errors import SinewyError
from sinewy.core.paths import MissingFileError, read_bounded
from sinewy.core.watch import watch_file
from sinewy.render.context import made_current

if TYPE_CHECKING:
    from sinewy.core.assets import MaterialData


MAX_IMAGE_BYTES = 256 << 20  # an image file read from disk


class TextureError(SinewyError, ValueError):
    """An image that cannot be read or has the wrong shape."""


@contextmanager
def open_image(source: Path | io.BytesIO, name: str, *,
               expected: tuple[int, int] | None = None) -> Iterator[Image.Image]:
    """``source`` opened by Pillow once its header's size is known to be within
    ``MAX_IMAGE_PIXELS`` (and to be ``expected``, (width, height), when given), before any
    pixel is decoded; every failure, in the ``with`` body too, is a ``TextureError`` naming
    ``name``. A path must be a regular file (a FIFO is never opened)."""
    if isinstance(source, Path):  # read whole, bounded: Pillow may ask a file for 4 GB
        try:
            source = io.BytesIO(read_bounded(source, max_bytes=MAX_IMAGE_BYTES, what=name))
        except OSError as exc:
            raise TextureError(exc.strerror) from None
    try:
        with Image.open(source) as image:
            width, height = image.size
            if width * height > MAX_IMAGE_PIXELS:
                raise TextureError(f"{name}: {width}x{height} pixels, more than the "
                                   f"{MAX_IMAGE_PIXELS} pixels an image may have")
            if expected is not None and (width, height) != tuple(expected):
                raise TextureError(f"{name}: the image is {width}x{height} pixels, its record "
                                   f"says {expected[0]}x{expected[1]}")
            yield image
    except TextureError:
        raise
    except MemoryError:  # a damaged file whose decoder asks for more than there is
        raise TextureError(f"{name}: not a readable image (it asks for more memory than "
                           "there is)") from None
    except Image.DecompressionBombError as exc:  # Pillow's own limit, past ours
        raise TextureError(f"{name}: more than the {MAX_IMAGE_PIXELS} pixels an image may "
                           f"have ({exc})") from None
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError, EOFError) as exc:
        raise TextureError(f"{name}: not a readable image ({exc})") from None


def decode_image(source: Path | io.BytesIO, name: str, *,
                 expected: tuple[int, int] | None = None) -> np.ndarray:
    """The pixels of an image file as (h, w, 4) RGBA8, or (h, w) for 16-bit grey (its high
    byte: Pillow's convert would clip), within the pixel budget (``open_image``)."""
    with open_image(source, name, expected=expected) as image:
        if image.mode.startswith("I;16"):
            return (np.asarray(image, np.uint16) >> 8).astype(np.uint8)
        return np.asarray(image.convert("RGBA"))


class Texture:
    """An RGBA8 image, uploaded to the GPU on first use; uv (0, 0) is the image's bottom-left.

    ``filter`` is ``"linear"`` or ``"nearest"`` (pixel art, sprite sheets without bleeding).
    """

    def __init__(
        self, pixels: np.ndarray, *, filter: str = "linear", name: str = "texture"
    ) -> None:
        array = np.asarray(pixels)
        if array.ndim == 2:
            array = np.stack([array] * 3 + [np.full_like(array, 255)], axis=-1)
        if array.ndim != 3 or array.shape[2] not in (3, 4) or array.dtype != np.uint8:
            raise TextureError(
                f"{name}: pixels have shape {array.shape} and dtype {array.dtype}, "
                "expected (H, W, 3 or 4) uint8"
            )
        if array.shape[2] == 3:
            array = np.concatenate([array, np.full((*array.shape[:2], 1), 255, np.uint8)], axis=2)
        if filter not in ("linear", "nearest"):
            raise TextureError(f"{name}: filter {filter!r}, expected 'linear' or 'nearest'")
        self.name = name
        self.pixels = np.ascontiguousarray(array)  # top row first, as images are stored
        self.filter = filter
        self._gpu: dict[int, tuple[moderngl.Context, moderngl.Texture]] = {}

    @classmethod
    def from_file(cls, path: str | Path, *, filter: str = "linear") -> Texture:
        """Load any image Pillow reads (PNG, JPEG, ...); a relative path is in the game's folder
        (``resolve_path``). In a watching App (``sinewy run --watch``) it reloads when the file
        changes."""
        try:
            path = resolve_path(path, what="image")
        except MissingFileError as exc:
            raise TextureError(str(exc)) from None
        texture = cls(decode_image(path, str(path)), filter=filter, name=str(path))
        watch_file(App.current(), path, texture.reload, what="image")
        return texture

    def reload(self, path: Path) -> None:
        """Take the pixels of the image file ``path`` (its GL textures are made again)."""
        self.pixels = Texture(decode_image(path, str(path)), name=str(path)).pixels
        for ctx, gl_texture in self._gpu.values():
            with made_current(ctx):
                gl_texture.release()
        self._gpu.clear()

    @classmethod
    def from_encoded(cls, data: bytes | np.ndarray, *, name: str = "image",
                     filter: str = "linear", expected: tuple[int, int] | None = None) -> Texture:
        """Decode an image file held in memory (PNG, JPEG, ...: an asset's ``ImageData.data``,
        whose record's ``expected`` (width, height) it must have); ``TextureError`` names
        ``name`` when it does not decode."""
        raw = data if isinstance(data, bytes) else bytes(np.asarray(data, np.uint8).data)
        source = io.BytesIO(raw)
        return cls(decode_image(source, name, expected=expected), filter=filter, name=name)

    @classmethod
    def solid(cls, color: tuple[int, int, int, int] = (255, 255, 255, 255)) -> Texture:
        """A 1x1 texture of one colour."""
        return cls(np.array([[color]], np.uint8), filter="nearest", name=f"solid{color}")

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return self.pixels.shape[1], self.pixels.shape[0]

    def texture(self, ctx: moderngl.Context) -> moderngl.Texture:
        """The GL texture in ``ctx``."""
        cached = self._gpu.get(id(ctx))
        if cached is None or cached[0] is not ctx:
            gl_texture = ctx.texture(self.size, 4, self.pixels[::-1].tobytes())
            gl_filter = moderngl.NEAREST if self.filter == "nearest" else moderngl.LINEAR
            gl_texture.filter = (gl_filter, gl_filter)
            gl_texture.repeat_x = gl_texture.repeat_y = False
            cached = (ctx, gl_texture)
            self._gpu[id(ctx)] = cached
        return cached[1]

    def release(self, ctx: moderngl.Context) -> None:
        """Free this texture in ``ctx``."""
        cached = self._gpu.pop(id(ctx), None)
        if cached is not None:
            cached[1].release()


WHITE = Texture.solid()


@dataclass(eq=False)
class Material:
    """A surface: base colour (RGBA, 0..1) multiplied by an optional texture, ``emissive``
    (RGB, added after lighting), ``metallic`` and ``roughness`` (0..1; the default, a rough
    non-metal, is Lambert: ``mesh.frag`` says how the lit path uses them)."""

    color: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    texture: Texture | None = None
    uniforms: dict[str, object] = field(default_factory=dict)
    emissive: tuple[float, float, float] = (0.0, 0.0, 0.0)
    metallic: float = 0.0
    roughness: float = 1.0

    def __post_init__(self) -> None:
        color = tuple(float(c) for c in self.color)
        if len(color) == 3:
            color = (*color, 1.0)
        if len(color) != 4 or not all(np.isfinite(color)):
            raise ValueError(
                f"Material color {self.color!r}: expected 3 or 4 components, all finite"
            )
        if self.texture is not None and not isinstance(self.texture, Texture):
            raise TypeError(
                f"Material texture {self.texture!r}: expected a Texture "
                "(Texture.from_file(path) loads one) or None"
            )
        self.color = color
        emissive = tuple(float(c) for c in self.emissive)
        if len(emissive) != 3 or not all(np.isfinite(emissive)) or min(emissive) < 0:
            raise ValueError(f"Material emissive {self.emissive!r}: expected 3 finite "
                             "components >= 0")
        self.emissive = emissive
        for name in ("metallic", "roughness"):
            value = float(getattr(self, name))
            if not 0.0 <= value <= 1.0:  # also refuses NaN
                raise ValueError(f"Material {name} {getattr(self, name)!r}: expected 0..1")
            setattr(self, name, value)

    def textures(self) -> list[Texture]:
        """The textures this material samples (for freeing them when no longer drawn)."""
        return [] if self.texture is None else [self.texture]

    @classmethod
    def from_data(cls, data: MaterialData, texture: Texture | None = None) -> Material:
        """The material of an asset's ``MaterialData`` (linear colours, encoded to sRGB here),
        with ``texture`` its decoded base colour image or None. A texture takes the place of
        the base colour's RGB (as an FBX mapped property: the map instead of the value, the
        value being the tool's unused default); the alpha (opacity) stays."""
        base = np.asarray(data.base_color, np.float64)
        rgb = (1.0, 1.0, 1.0) if texture is not None else srgb_encode(base[:3])
        return cls((*rgb, float(np.clip(base[3], 0.0, 1.0))), texture,
                   emissive=srgb_encode(data.emissive),
                   metallic=float(np.clip(data.metallic, 0.0, 1.0)),
                   roughness=float(np.clip(data.roughness, 0.0, 1.0)))


def srgb_encode(linear: np.ndarray) -> tuple[float, ...]:
    """Linear colour components (clipped to 0..1) in sRGB encoding (IEC 61966-2-1)."""
    c = np.clip(np.asarray(linear, np.float64), 0.0, 1.0)
    encoded = np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)
    return tuple(float(v) for v in encoded)
