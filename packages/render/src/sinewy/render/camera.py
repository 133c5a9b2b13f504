"""Cameras as components: 3D perspective and 2D orthographic, each with a viewport and clears.

A camera's entity may carry a ``Transform`` (its world matrix places the camera; it looks down
its local -Z). Cameras draw in ascending ``order``: a 3D scene first, then a 2D HUD on top.
Camera3D draws the GraphicsObjects, Camera2D the sprites.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from sinewy.core.math import affine_inverse, look_at, mat_to_quat, orthographic, perspective
from sinewy.render.transform import Transform

if TYPE_CHECKING:
    from sinewy.core.app import App

Color = tuple[float, float, float, float]


def _check_viewport(viewport: tuple[float, float, float, float], kind: str) -> None:
    x, y, w, h = viewport
    if not (0 <= x < 1 and 0 <= y < 1 and 0 < w <= 1 - x + 1e-6 and 0 < h <= 1 - y + 1e-6):
        raise ValueError(
            f"{kind}.viewport {viewport!r}: expected (x, y, width, height) fractions of the frame"
            " inside [0, 1]"
        )


@dataclass(eq=False)
class Camera:
    """Shared camera settings.

    ``viewport``: (x, y, width, height) as fractions of the frame, origin bottom-left.
    ``clear_color``: RGBA the viewport is cleared to first, or None to keep what is there.
    ``clear_depth``: clear the depth buffer in the viewport first.
    """

    viewport: tuple[float, float, float, float] = (0.0, 0.0, 1.0, 1.0)
    clear_color: Color | None = (0.0, 0.0, 0.0, 1.0)
    clear_depth: bool = True
    order: int = 0

    def pixel_viewport(self, frame_size: tuple[int, int]) -> tuple[int, int, int, int]:
        """The viewport in pixels of a frame of ``frame_size``, at least 1x1."""
        width, height = frame_size
        x, y, w, h = self.viewport
        px, py = round(x * width), round(y * height)
        return px, py, max(1, round(w * width)), max(1, round(h * height))

    def view_projection(self, view: np.ndarray, viewport: tuple[int, int, int, int]) -> np.ndarray:
        """Projection @ view for a viewport of this pixel size."""
        raise NotImplementedError


@dataclass(eq=False)
class Camera3D(Camera):
    """Perspective camera: vertical field of view ``fov_y`` (radians), clip planes."""

    fov_y: float = np.pi / 3
    near: float = 0.1
    far: float = 100.0

    def __post_init__(self) -> None:
        _check_viewport(self.viewport, "Camera3D")
        if not 0 < self.fov_y < np.pi:
            raise ValueError(f"Camera3D.fov_y {self.fov_y!r}: expected radians in (0, pi)")
        if not 0 < self.near < self.far:
            raise ValueError(f"Camera3D near {self.near!r}, far {self.far!r}: need 0 < near < far")

    def view_projection(self, view: np.ndarray, viewport: tuple[int, int, int, int]) -> np.ndarray:
        """Perspective @ view with the viewport's aspect ratio."""
        aspect = viewport[2] / viewport[3]
        return (perspective(self.fov_y, aspect, self.near, self.far) @ view).astype(np.float32)


@dataclass(eq=False)
class Camera2D(Camera):
    """Orthographic camera for sprites and HUDs.

    ``height``: world units shown from bottom to top of the viewport; None shows one unit per
    pixel with the origin at the bottom-left (a HUD). Otherwise the view is centred on the
    camera's position.
    """

    height: float | None = None
    clear_depth: bool = False

    def __post_init__(self) -> None:
        _check_viewport(self.viewport, "Camera2D")
        if self.height is not None and not self.height > 0:
            raise ValueError(f"Camera2D.height {self.height!r}: expected a positive size or None")

    def view_projection(self, view: np.ndarray, viewport: tuple[int, int, int, int]) -> np.ndarray:
        """Orthographic projection @ view for this viewport."""
        width_px, height_px = viewport[2], viewport[3]
        if self.height is None:
            projection = orthographic(0.0, width_px, 0.0, height_px, -1.0, 1.0)
        else:
            half_h = self.height / 2
            half_w = half_h * width_px / height_px
            projection = orthographic(-half_w, half_w, -half_h, half_h, -1.0, 1.0)
        return (projection @ view).astype(np.float32)


def camera_view(world: np.ndarray) -> np.ndarray:
    """The view matrix of a camera placed by ``world`` (its inverse)."""
    return affine_inverse(world).astype(np.float32)


def look_rotation(
    eye: Sequence[float], target: Sequence[float], up: Sequence[float] = (0.0, 1.0, 0.0)
) -> np.ndarray:
    """The xyzw rotation that turns a camera at ``eye`` (looking down -Z) towards ``target``."""
    view = look_at(np.asarray(eye, np.float32), np.asarray(target, np.float32),
                   np.asarray(up, np.float32))
    return mat_to_quat(affine_inverse(view)[:3, :3]).astype(np.float32)


def spawn_camera(
    app: App,
    camera: Camera,
    position: Sequence[float] = (0.0, 0.0, 0.0),
    target: Sequence[float] | None = None,
    up: Sequence[float] = (0.0, 1.0, 0.0),
) -> int:
    """A camera entity with a Transform at ``position``, looking at ``target`` when given."""
    rotation = (0.0, 0.0, 0.0, 1.0) if target is None else look_rotation(position, target, up)
    return app.spawn(camera, Transform(position, rotation))
