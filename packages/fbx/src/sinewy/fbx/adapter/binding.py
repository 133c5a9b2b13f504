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




def _vec3(props: Any, name: str) -> np.ndarray:
    prop = props.find_prop(name)
    return np.zeros(3) if prop is None else np.array(tuple(prop.value_vec4)[:3], np.float64)


def rotation_space_off(node: Any) -> bool:
    """Whether FBX leaves out a rotation space (RotationOrder other than XYZ, PreRotation or
    PostRotation) that the node has: RotationActive off, or RotationSpaceForLimitOnly on. ufbx
    C 0.21.1 (the binding's) applies it regardless; ufbx C >= 0.23 and the authoring tools do
    not (docs/fbx.md, Rotation space)."""
    props = node.props
    if node.is_root or node.has_adjust_transform or (
            props.find_int("RotationActive", 1) != 0
            and props.find_int("RotationSpaceForLimitOnly", 0) == 0):
        return False
    return (int(node.rotation_order) != 0 or bool(_vec3(props, "PreRotation").any())
            or bool(_vec3(props, "PostRotation").any()))


def _euler(node: Any, stack: Any, time: float) -> np.ndarray:
    """Lcl Rotation (degrees) at rest, or at ``time`` of the first layer of ``stack`` that
    animates it."""
    import ufbx

    if stack is not None:
        for layer in items(stack.layers):
            prop = pin(ufbx.find_anim_prop(layer, node, "Lcl Rotation"))
            if prop is not None:
                value = pin(ufbx.evaluate_anim_value_vec3(pin(prop.anim_value), time))
                return np.array(tuple(value), np.float64)
    return np.array(tuple(node.euler_rotation), np.float64)


def local_trs(node: Any, stack: Any = None, time: float = 0.0) -> np.ndarray:
    """A node's local T, R (x, y, z, w), S as (10,), at rest (``stack`` None) or at ``time`` of
    ``stack``, without the rotation space where ``rotation_space_off`` says: the rotation is
    then Lcl Rotation in XYZ order alone, about the same pivots."""
    from sinewy.core.math import quat_from_euler, quat_rotate

    local = (node.local_transform if stack is None
             else pin(node.evaluate_transform(pin(stack.anim), time)))
    t, r, s = transform(local)
    if rotation_space_off(node):
        props = node.props
        # T + Roff + Rp + R @ (Soff + Sp - S * Sp - Rp): only R changes.
        pivot = _vec3(props, "ScalingPivot")
        arm = _vec3(props, "ScalingOffset") + pivot - s * pivot - _vec3(props, "RotationPivot")
        fixed = quat_from_euler(np.radians(_euler(node, stack, time)), "XYZ")
        t = t + quat_rotate(fixed, arm) - quat_rotate(r, arm)
        r = fixed
    return np.concatenate([t, r, s])
