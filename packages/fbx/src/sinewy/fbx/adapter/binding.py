"""The ufbx 0.0.5 binding made safe (docs/fbx.md, The ufbx binding): loading, pinning every element
wrapper and native list with a large extra reference count, reading lists once by index and
copying into numpy. Only the ``adapter`` package imports ufbx; it runs in a worker child."""

from __future__ import annotations

import ctypes
from pathlib import Path
from typing import Any

import numpy as np

from .. import space
from ..diagnose import diagnose
from ..errors import FbxError

#: Sample rate used when a file's frame rate is missing or absurd.
FALLBACK_FPS = 30.0

_PIN = 1 << 24


def pin(obj: Any) -> Any:
    """Give a binding object a large extra reference count so it is never freed (docs/fbx.md)."""
    if obj is not None:
        ctypes.c_ssize_t.from_address(id(obj)).value += _PIN
    return obj


def items(native_list: Any) -> list[Any]:
    """A native list read once by index into a Python list, every item pinned."""
    pin(native_list)
    return [pin(native_list[i]) for i in range(len(native_list))]


def array(native_list: Any, dtype: Any, width: int = 0) -> np.ndarray:
    """A copy of a buffer-exporting native list (pinned first) as numpy."""
    pin(native_list)
    count = len(native_list)
    if count == 0:
        return np.zeros((0, width) if width else (0,), dtype=dtype)
    return np.array(native_list, dtype=dtype, copy=True)


def matrix(m: Any) -> np.ndarray:
    """A ufbx ``Matrix`` (four columns) as a (4, 4) float64 column-vector matrix."""
    out = np.eye(4)
    for column in range(4):
        out[:3, column] = m[column]
    return out


def load(path: str) -> Any:
    """The scene of an FBX file, loaded as docs/fbx.md says, every element pinned."""
    import ufbx

    try:
        scene = ufbx.load_file(
            path,
            inherit_mode_handling=ufbx.InheritModeHandling.COMPENSATE,
            file_format=ufbx.FileFormat.FBX,
            generate_missing_normals=True,
        )
    except ufbx.UfbxError as error:
        message = str(error).strip() or type(error).__name__
        hint = diagnose(Path(path).read_bytes())
        raise FbxError(f"not a readable FBX file: {hint or 'the reader rejected its content'} "
                       f"(ufbx: {message})") from None
    pin(scene)
    items(scene.elements)
    return scene


def conversion(scene: Any, warnings: list[str]) -> tuple[np.ndarray, float]:
    """The source axes as a permutation and the unit in metres (with warnings on fallbacks)."""
    settings = scene.settings
    axes = settings.axes
    try:
        permutation = space.axis_permutation(int(axes.right), int(axes.up), int(axes.front))
    except ValueError as error:
        warnings.append(f"scene settings: {error}; assuming Y up, right-handed")
        permutation = np.eye(3)
    unit = float(settings.unit_meters)
    if not np.isfinite(unit) or unit <= 0:
        warnings.append(f"scene settings: unit {unit} m is invalid; assuming centimetres")
        unit = 0.01
    return permutation, unit


def frame_rate(scene: Any, warnings: list[str]) -> float:
    fps = float(scene.settings.frames_per_second)
    if not np.isfinite(fps) or not 1.0 <= fps <= 1000.0:
        warnings.append(f"scene settings: frame rate {fps} is invalid; sampling at "
                        f"{FALLBACK_FPS:g} Hz")
        return FALLBACK_FPS
    return fps


def transform(t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return np.array(t.translation), np.array(t.rotation), np.array(t.scale)

