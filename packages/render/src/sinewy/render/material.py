"""Textures (images loaded by Pillow) and materials (colour and texture of a surface)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import moderngl
import numpy as np
from PIL import Image, UnidentifiedImageError
from sinewy.core.app import resolve_path
from sinewy.core.paths import MissingFileError


class TextureError(ValueError):
    """An image that cannot be read or has the wrong shape."""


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
        (``resolve_path``)."""
        try:
            path = resolve_path(path, what="image")
        except MissingFileError as exc:
            raise TextureError(str(exc)) from None
        try:
            with Image.open(path) as image:
                if image.mode.startswith("I;16"):  # 16-bit grey: Pillow's convert would clip
                    pixels = (np.asarray(image, np.uint16) >> 8).astype(np.uint8)
                else:
                    pixels = np.asarray(image.convert("RGBA"))
        except FileNotFoundError:
            raise TextureError(f"{path}: no such image file") from None
        except (UnidentifiedImageError, OSError) as exc:
            raise TextureError(f"{path}: not a readable image ({exc})") from None
        return cls(pixels, filter=filter, name=str(path))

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
    """A surface: base colour (RGBA, 0..1) multiplied by an optional texture."""

    color: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    texture: Texture | None = None
    uniforms: dict[str, object] = field(default_factory=dict)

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
