"""glTF animations baked densely into ``RawClip`` s for the shared key reduction.

Each sampler is evaluated as the spec says (LINEAR: lerp, rotations slerp along the shorter arc;
STEP: the last key at or before the time; CUBICSPLINE: the Hermite spline through the values
with the in/out tangents scaled by the key interval; before the first key and after the last the
value holds) at the clip's sample grid. The grid is the lowest common frame rate every LINEAR
key time lies on (so the runtime's lerp/slerp between grid frames plays a LINEAR clip exactly);
a clip with STEP or CUBICSPLINE samplers gets at least ``CURVE_RATE`` to follow its curves.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from sinewy.core.assets import Nodes
from sinewy.core.assets.layout import MAX_FRAMES
from sinewy.core.math import slerp
from sinewy.offline.reduce import WORK_LIMIT
from sinewy.offline.scene import RawClip

from .document import Document

#: Frame rates tried for a clip's grid, lowest first.
RATES = (24.0, 25.0, 30.0, 48.0, 50.0, 60.0, 72.0, 90.0, 96.0, 100.0, 120.0, 240.0)
#: Key times within this many frames of a grid frame lie on it.
ON_GRID = 1e-3
#: The least rate of a clip that has STEP or CUBICSPLINE samplers.
CURVE_RATE = 120.0
_PATHS = {"translation": 3, "rotation": 4, "scale": 3}
#: The longest clip (s): MAX_FRAMES samples at the lowest rate.
LONGEST = (MAX_FRAMES - 1) / RATES[0]


def grid_rate(times: list[np.ndarray], curves: bool, duration: float) -> float:
    """The lowest rate of ``RATES`` on whose grid every key time lies (with ``curves``, at
    least ``CURVE_RATE``); the highest that keeps the clip under ``MAX_FRAMES`` when none
    does (LINEAR keys off the grid are then resampled within 1/240 s)."""
    fits = [r for r in RATES if math.ceil(duration * r) + 1 <= MAX_FRAMES] or [RATES[0]]
    for rate in fits:
        if curves and rate < CURVE_RATE:
            continue
        if all(np.abs(t * rate - np.round(t * rate)).max(initial=0.0) <= ON_GRID for t in times):
            return rate
    return fits[-1]


def sample(times: np.ndarray, values: np.ndarray, interpolation: str, at: np.ndarray, *,
           rotation: bool) -> np.ndarray:
    """A sampler's output at times ``at``: ``(len(at), width)`` float64. ``values`` has one row
    per key (three per key for CUBICSPLINE: in-tangent, value, out-tangent)."""
    times = np.asarray(times, np.float64)
    values = np.asarray(values, np.float64)
    last = len(times) - 1
    if interpolation == "CUBICSPLINE":
        tangent_in, points, tangent_out = values[0::3], values[1::3], values[2::3]
    else:
        points = values
    i0 = np.clip(np.searchsorted(times, at, side="right") - 1, 0, max(last - 1, 0))
    i1 = np.minimum(i0 + 1, last)
    span = times[i1] - times[i0]
    s = np.clip((at - times[i0]) / np.where(span > 0, span, 1.0), 0.0, 1.0)[:, None]
    before, after = at <= times[0], at >= times[-1]
    if interpolation == "STEP":
        result = np.where(s >= 1.0, points[i1], points[i0])
    elif interpolation == "CUBICSPLINE":
        s2, s3 = s * s, s * s * s
        d = span[:, None]
        result = ((2 * s3 - 3 * s2 + 1) * points[i0] + (s3 - 2 * s2 + s) * d * tangent_out[i0]
                  + (-2 * s3 + 3 * s2) * points[i1] + (s3 - s2) * d * tangent_in[i1])
        if rotation:
            result /= np.maximum(np.linalg.norm(result, axis=1, keepdims=True), 1e-12)
    elif rotation:
        result = slerp(_unit(points[i0]), _unit(points[i1]), s[:, 0])
    else:
        result = points[i0] + (points[i1] - points[i0]) * s
    result = np.where(before[:, None], points[0], result)
    return np.where(after[:, None], points[last], result)


def _unit(q: np.ndarray) -> np.ndarray:
    return q / np.maximum(np.linalg.norm(q, axis=-1, keepdims=True), 1e-12)


def _continuous(rotation: np.ndarray) -> np.ndarray:
    """Quaternions ``(F, N, 4)`` flipped into one hemisphere frame to frame, per node."""
    dots = np.einsum("fnk,fnk->fn", rotation[1:], rotation[:-1])
    flips = np.cumsum(dots < 0, axis=0) % 2
    rotation[1:] *= np.where(flips[..., None] == 1, -1.0, 1.0)
    return rotation


def read_clips(doc: Document, rows: dict[int, int], nodes: Nodes,
               channels: dict[int, tuple[int, int]], rest_weights: np.ndarray,
               warnings: list[str]) -> list[RawClip]:
    """Every animation as a ``RawClip`` over ``nodes`` (glTF node -> row in ``rows``);
    ``channels`` maps a glTF node to its mesh's blend channels (first, count) in the asset's
    numbering, ``rest_weights`` the un-animated weights of all channels."""
    clips = []
    for a, animation in enumerate(doc.items("animations")):
        where = f"animations[{a}]"
        if not isinstance(animation, dict):
            raise doc.fail(where, "expected an object")
        tracks = _tracks(doc, animation, where, rows, channels, warnings)
        if not tracks:
            warnings.append(f"{where}: no channel animates a node of the scene, skipped")
            continue
        duration = max(float(t[-1]) for _, _, t, _, _ in tracks)
        if duration > LONGEST:
            raise doc.fail(where, f"keys up to {duration:.6g} s, expected a clip of at most "
                                  f"{LONGEST:.0f} s ({MAX_FRAMES} frames at {RATES[0]:g} Hz)")
        curves = any(kind != "LINEAR" for _, _, _, _, kind in tracks)
        rate = grid_rate([t for _, _, t, _, _ in tracks], curves, duration)
        frames = math.ceil(duration * rate - ON_GRID) + 1
        if frames * max(len(nodes), len(rest_weights), 1) > WORK_LIMIT:
            raise doc.fail(where, f"{frames} frames ({duration:.6g} s at {rate:g} Hz) of "
                                  f"{len(nodes)} nodes, expected at most {WORK_LIMIT} "
                                  "node-frames per clip")
        at = np.arange(frames, dtype=np.float64) / rate
        trs = {"translation": np.broadcast_to(nodes.translation, (frames, len(nodes), 3)),
               "rotation": np.broadcast_to(nodes.rotation, (frames, len(nodes), 4)),
               "scale": np.broadcast_to(nodes.scale, (frames, len(nodes), 3))}
        trs = {k: v.astype(np.float64) for k, v in trs.items()}
        weights = np.broadcast_to(rest_weights, (frames, len(rest_weights))).astype(np.float64)
        for target, path, times, values, kind in tracks:
            if path == "weights":
                first, count = channels[target]
                weights[:, first:first + count] = sample(times, values, kind, at,
                                                         rotation=False)
            else:
                trs[path][:, rows[target]] = sample(times, values, kind, at,
                                                    rotation=path == "rotation")
        name = animation.get("name")
        clips.append(RawClip(
            name=name if isinstance(name, str) and name else f"animation{a}",
            start_time=0.0, duration=(frames - 1) / rate, sample_rate=rate, source_fps=rate,
            translation=trs["translation"].astype(np.float32),
            rotation=_continuous(_unit(trs["rotation"])).astype(np.float32),
            scale=trs["scale"].astype(np.float32),
            weights=weights.astype(np.float32)))
    return clips


def _tracks(doc: Document, animation: dict[str, Any], where: str, rows: dict[int, int],
            channels: dict[int, tuple[int, int]], warnings: list[str]
            ) -> list[tuple[int, str, np.ndarray, np.ndarray, str]]:
    """``(glTF node, path, key times, values, interpolation)`` of each usable channel."""
    samplers = animation.get("samplers", [])
    animated = animation.get("channels", [])
    if not isinstance(samplers, list) or not isinstance(animated, list):
        raise doc.fail(where, "expected samplers and channels arrays")
    tracks = []
    for c, channel in enumerate(animated):
        field = f"{where}.channels[{c}]"
        target = channel.get("target") if isinstance(channel, dict) else None
        if not isinstance(target, dict):
            raise doc.fail(f"{field}.target", "expected an object")
        node, path = target.get("node"), target.get("path")
        if path not in (*_PATHS, "weights"):
            warnings.append(f"{field}.target.path {path!r}: not animated (KHR_animation_pointer "
                            "and others are not read)")
            continue
        if not isinstance(node, int) or node not in rows:
            continue
        if path == "weights" and node not in channels:
            raise doc.fail(f"{field}.target", f"weights of node {node}, which has no morph "
                                              "targets")
        s = channel.get("sampler")
        if isinstance(s, bool) or not isinstance(s, int) or not 0 <= s < len(samplers) or \
                not isinstance(samplers[s], dict):
            raise doc.fail(f"{field}.sampler", f"{s!r}: expected an index into samplers")
        sampler = samplers[s]
        kind = sampler.get("interpolation", "LINEAR")
        if kind not in ("LINEAR", "STEP", "CUBICSPLINE"):
            raise doc.fail(f"{where}.samplers[{s}].interpolation",
                           f"{kind!r}: expected LINEAR, STEP or CUBICSPLINE")
        times = doc.accessor(sampler.get("input"), f"{where}.samplers[{s}].input")
        values = doc.accessor(sampler.get("output"), f"{where}.samplers[{s}].output")
        times = times.reshape(-1).astype(np.float64)
        if times.min() < 0 or (len(times) > 1 and np.any(np.diff(times) <= 0)):
            raise doc.fail(f"{where}.samplers[{s}].input", "expected increasing key times >= 0")
        width = _PATHS.get(path) or channels[node][1]
        per_key = 3 if kind == "CUBICSPLINE" else 1
        if values.ndim != 2 or values.size != len(times) * per_key * width or \
                (path != "weights" and values.shape[1] != width):
            raise doc.fail(f"{where}.samplers[{s}].output", f"{values.shape}: expected "
                           f"{len(times) * per_key} keys of {width} values")
        tracks.append((node, path, times, values.reshape(-1, width).astype(np.float64), kind))
    return tracks
