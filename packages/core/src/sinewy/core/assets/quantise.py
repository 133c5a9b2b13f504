"""The one place where clip key values are quantised and dequantised (the converter and the
runtime share these; docs/format.md, Clip tracks).

A quantised track stores integer codes on a grid of step ``2 ** (-step / 8)`` (``step`` 0..255).
Translations and scales keep their three components. A rotation (a unit quaternion, xyzw) has a
``layout``: 0..3 keep the other three components in order and drop component ``layout``, which
decoding rebuilds as the non-negative square root of what the kept ones leave (each key is
quantised on the hemisphere where that component is >= 0); ``FOUR`` keeps all four components.
Decoded rotations are normalised.
"""

from __future__ import annotations

import numpy as np

from .model import ROTATION

#: Grid steps per octave: the step of code ``step`` is ``2 ** (-step / STEP_DIVISIONS)``.
STEP_DIVISIONS = 8
#: Rotation layout that keeps all four components.
FOUR = 4
_SATURATE = float(2**62)
#: For each dropped component, the kept components in order.
KEEP = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]], dtype=np.intp)


def step_size(step: np.ndarray | int) -> np.ndarray:
    """The grid step (float64) of step codes 0..255."""
    return np.exp2(-np.asarray(step, dtype=np.float64) / STEP_DIVISIONS)


def value_width(channel: int, layout: int) -> int:
    """Stored components per key: 4 for a rotation kept whole, else 3."""
    return 4 if channel == ROTATION and layout == FOUR else 3


def quantise(values: np.ndarray, channel: int, layout: int, step: np.ndarray | int) -> np.ndarray:
    """Codes (int64 ``(..., width)``) of values ``(..., 3|4)``; ``step`` is a code or an array of
    codes broadcasting against the leading axes. Codes saturate at ``+-2**62`` (far past what
    the stream stores: such a track keeps float32 values)."""
    v = np.asarray(values, dtype=np.float64)
    delta = step_size(step)[..., None]
    if channel == ROTATION and layout != FOUR:
        v = v * np.where(v[..., layout:layout + 1] < 0, -1.0, 1.0)
        v = v[..., KEEP[layout]]
    limit = _SATURATE * delta
    return np.rint(np.clip(v, -limit, limit) / delta).astype(np.int64)


def dequantise(codes: np.ndarray, channel: np.ndarray | int, layout: np.ndarray | int,
               step: np.ndarray | int) -> np.ndarray:
    """Values (float32 ``(..., 4)``; translations and scales in the first three columns, the
    fourth 0) of codes ``(..., 4)`` (a track of width 3 leaves the fourth column unused).
    ``channel``, ``layout`` and ``step`` are scalars or arrays over the leading axes."""
    v = np.asarray(codes) * step_size(step)[..., None]
    rotation = np.asarray(channel) == ROTATION
    if rotation.ndim == 0 and not rotation:  # translations or scales only
        v[..., 3] = 0.0
        return v.astype(np.float32)
    layout = np.asarray(layout, dtype=np.intp)
    if layout.ndim == 0 and layout == FOUR:
        q = v
    else:
        kept = v[..., :3]
        rest = np.sqrt(np.maximum(0.0, 1.0 - np.einsum("...i,...i->...", kept, kept)))
        dropped = np.concatenate([kept, rest[..., None]], axis=-1)  # kept, then dropped
        if layout.ndim == 0:  # one layout: a column permutation
            q = dropped[..., _ORDER[layout]]
        else:
            order = np.broadcast_to(_ORDER[layout], v.shape)
            q = np.where((layout == FOUR)[..., None], v,
                         np.take_along_axis(dropped, order, axis=-1))
    norm = np.sqrt(np.einsum("...i,...i->...", q, q))
    q = q / np.where(norm > 0, norm, 1.0)[..., None]
    if rotation.ndim == 0:
        return q.astype(np.float32)
    v[..., 3] = 0.0
    return np.where(rotation[..., None], q, v).astype(np.float32)


# Per layout, where each xyzw component is in (kept components, dropped one); FOUR: as stored.
_ORDER = np.array([np.argsort([*KEEP[k], k]) for k in range(4)] + [[0, 1, 2, 3]], dtype=np.intp)
