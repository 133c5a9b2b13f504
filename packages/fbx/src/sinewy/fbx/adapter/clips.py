"""Animation stacks baked into dense per-frame local TRS (``RawClip``), with curves past their
keys extrapolated as their pre/post-infinity modes say, and blend channel weights per frame."""

from __future__ import annotations

from typing import Any

import numpy as np
from sinewy.offline.scene import RawClip

from .. import space
from ..errors import FbxError
from .binding import items, local_trs, pin, rotation_space_off

#: Frames per clip that the format's uint16 key frame numbers can address.
MAX_FRAMES = 65536


def _key_arrays(native_keys: Any, width: int) -> tuple[np.ndarray, np.ndarray]:
    keys = items(native_keys)
    times = np.array([k.time for k in keys], dtype=np.float64)
    values = np.array([tuple(k.value) for k in keys], dtype=np.float64).reshape(-1, width)
    return times, values


def _resample(times: np.ndarray, values: np.ndarray, at: np.ndarray, rotation: bool) -> np.ndarray:
    """Values of baked keys at times ``at``: lerp, or shortest-path slerp for rotations (exact at
    keys); held before the first and after the last key."""
    if len(times) == 1:
        return np.repeat(values, len(at), axis=0)
    upper = np.clip(np.searchsorted(times, at, side="right"), 1, len(times) - 1)
    lower = upper - 1
    span = times[upper] - times[lower]
    f = np.clip((at - times[lower]) / np.where(span > 0, span, 1.0), 0.0, 1.0)[:, None]
    a, b = values[lower], values[upper]
    if not rotation:
        return a + (b - a) * f
    cos = np.sum(a * b, axis=1, keepdims=True)
    b = np.where(cos < 0, -b, b)
    angle = np.arccos(np.clip(np.abs(cos), 0.0, 1.0))
    sin = np.sin(angle)
    small = sin < 1e-6
    wa = np.where(small, 1.0 - f, np.sin((1.0 - f) * angle) / np.where(small, 1.0, sin))
    wb = np.where(small, f, np.sin(f * angle) / np.where(small, 1.0, sin))
    q = wa * a + wb * b
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _continuous(rotation: np.ndarray) -> np.ndarray:
    """Flip quaternions (F, N, 4) frame to frame onto one hemisphere per node."""
    out = rotation.copy()
    for frame in range(1, len(out)):
        flip = np.sum(out[frame] * out[frame - 1], axis=1) < 0
        out[frame, flip] *= -1
    return out

def _end_keys(curve: Any) -> tuple[Any, Any]:
    """A curve's first and last keyframes (pinned), or (None, None): only those two are read
    (a motion-capture curve has thousands)."""
    if curve is None:
        return None, None
    keyframes = pin(pin(curve).keyframes)
    count = len(keyframes)
    if not count:
        return None, None
    return pin(keyframes[0]), pin(keyframes[count - 1])


def _extrapolated_nodes(stack: Any, node_rows: dict[int, int], begin: float, end: float
                        ) -> set[int]:
    """Rows of the nodes with a curve that ends (or starts) inside the stack and goes on past
    its keys with a mode other than constant: ``bake_anim`` stops at the last key (and starts
    at the first) and the hold there is only right for constant extrapolation."""
    rows = set()
    for layer in items(stack.layers):
        for prop in items(layer.anim_props):
            row = node_rows.get(pin(prop.element).element_id)
            if row is None or row in rows:
                continue
            for curve in pin(prop.anim_value).curves:
                first, last = _end_keys(curve)
                if first is not None and (
                        (first.time > begin and int(curve.pre_extrapolation.mode))
                        or (last.time < end and int(curve.post_extrapolation.mode))):
                    rows.add(row)
                    break
    return rows


def read_clips(scene: Any, nodes: list[Any], rest: np.ndarray, permutation: np.ndarray,
               unit: float, fps: float, channels: list[Any]) -> list[RawClip]:
    """Every stack as a ``RawClip``: frame ``f`` at ``begin + f / fps``; ``nodes`` are the ufbx
    nodes of the rows, ``channels`` the blend channels in the asset's numbering."""
    import ufbx

    node_rows = {node.element_id: row for row, node in enumerate(nodes)}
    typed_rows = {node.typed_id: row for row, node in enumerate(nodes)}
    clips = []
    for stack in items(scene.anim_stacks):
        begin, end = float(stack.time_begin), float(stack.time_end)
        if not (np.isfinite(begin) and np.isfinite(end)) or end < begin:
            raise FbxError(f"stack {stack.name!r}: time range {begin}..{end} s is invalid")
        frames = round((end - begin) * fps) + 1
        if frames > MAX_FRAMES:
            raise FbxError(f"stack {stack.name!r}: {frames} frames at {fps:g} Hz exceed the "
                           f"{MAX_FRAMES} a clip can hold")
        duration = (frames - 1) / fps
        at = begin + np.arange(frames) / fps
        trs = np.repeat(rest[None], frames, axis=0)
        anim = pin(stack.anim)
        baked = pin(ufbx.bake_anim(scene, anim, resample_rate=fps))
        moved = set()
        for baked_node in items(baked.nodes):
            row = typed_rows.get(baked_node.typed_id)
            if row is None:
                continue
            moved.add(row)
            for channel, native, width in ((0, baked_node.translation_keys, 3),
                                           (1, baked_node.rotation_keys, 4),
                                           (2, baked_node.scale_keys, 3)):
                times, values = _key_arrays(native, width)
                if len(times):
                    columns = slice(0, 3) if channel == 0 else (
                        slice(3, 7) if channel == 1 else slice(7, 10))
                    trs[:, row, columns] = _resample(times, values, at, channel == 1)
        # Evaluated frame by frame: curves extrapolated past their keys, and the nodes whose
        # rotation space ufbx applies when it should not (``bake_anim`` has both wrong).
        resampled = _extrapolated_nodes(stack, node_rows, begin, end)
        resampled |= {row for row in moved if rotation_space_off(nodes[row])}
        for row in sorted(resampled):
            trs[:, row] = [local_trs(nodes[row], stack, float(t)) for t in at]
        t, r, s = space.convert_trs(permutation, unit, trs[..., :3], trs[..., 3:7], trs[..., 7:])
        weights = np.array([[channel.evaluate_blend_weight(anim, float(time))
                             for channel in channels] for time in at], np.float32)
        clips.append(RawClip(
            name=stack.name,
            start_time=begin,
            duration=duration,
            sample_rate=fps,
            source_fps=fps,
            translation=t.astype(np.float32),
            rotation=_continuous(r).astype(np.float32),
            scale=s.astype(np.float32),
            weights=weights.reshape(frames, len(channels)),
        ))
    return clips
