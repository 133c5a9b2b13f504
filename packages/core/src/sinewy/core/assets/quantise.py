"""The one place where track values are quantised and dequantised (the converter and runtime
share these). Rotations: smallest three, 16 bits each, plus the dropped component's index;
translations and scales: 16 bits per component within the track's own min/extent.
"""

from __future__ import annotations

import numpy as np

_SQRT2 = np.float32(np.sqrt(2.0))
_Q = 65535.0


def quantise_rotations(quats: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(n, 4)`` xyzw -> uint16 ``(n, 4)``: three kept components, then the
    index 0..3 of the dropped (largest magnitude, made positive) component."""
    q = np.asarray(quats, dtype=np.float64).reshape(-1, 4)
    norm = np.linalg.norm(q, axis=1, keepdims=True)
    q = q / np.where(norm > 0, norm, 1.0)
    dropped = np.argmax(np.abs(q), axis=1)
    rows = np.arange(len(q))
    q = q * np.where(q[rows, dropped] < 0, -1.0, 1.0)[:, None]
    keep = _KEEP[dropped]  # (n, 3) column indices of the kept components
    kept = q[rows[:, None], keep]
    code = np.rint((np.clip(kept * np.sqrt(2.0), -1.0, 1.0) + 1.0) * 0.5 * _Q)
    out = np.empty((len(q), 4), dtype=np.uint16)
    out[:, :3] = code
    out[:, 3] = dropped
    return out


def dequantise_rotations(codes: np.ndarray) -> np.ndarray:
    """uint16 ``(n, 4)`` from ``quantise_rotations`` -> unit quaternions float32 ``(n, 4)`` xyzw.

    Raises ``ValueError`` when a dropped-component index is not 0..3."""
    codes = np.asarray(codes).reshape(-1, 4)
    dropped = codes[:, 3].astype(np.intp)
    if len(dropped) and int(dropped.max()) > 3:
        raise ValueError(f"quantised rotation: dropped component index {int(dropped.max())} "
                         "(expected 0..3)")
    kept = (codes[:, :3].astype(np.float32) / np.float32(_Q) * 2 - 1) / _SQRT2
    rows = np.arange(len(codes))
    out = np.empty((len(codes), 4), dtype=np.float32)
    out[rows[:, None], _KEEP[dropped]] = kept
    out[rows, dropped] = np.sqrt(np.maximum(0.0, 1.0 - np.sum(kept * kept, axis=1)))
    return out


def quantise_vectors(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vectors ``(n, 3)`` -> (uint16 ``(n, 3)``, float32 ``(6,)`` range = min xyz, extent xyz)."""
    v = np.asarray(values, dtype=np.float64).reshape(-1, 3)
    if len(v) == 0:
        return np.zeros((0, 3), np.uint16), np.zeros(6, np.float32)
    lo = v.min(axis=0).astype(np.float32)
    extent = (v.max(axis=0) - lo).astype(np.float32)
    scale = np.where(extent > 0, _Q / np.where(extent > 0, extent, 1.0), 0.0)
    codes = np.rint(np.clip((v - lo) * scale, 0.0, _Q)).astype(np.uint16)
    return codes, np.concatenate([lo, extent]).astype(np.float32)


def dequantise_vectors(codes: np.ndarray, value_range: np.ndarray) -> np.ndarray:
    """uint16 ``(n, 3)`` and a ``(6,)`` range -> float32 ``(n, 3)``: min + extent * q / 65535."""
    rng = np.asarray(value_range, dtype=np.float32)
    q = np.asarray(codes).reshape(-1, 3).astype(np.float32)
    return rng[:3] + rng[3:6] * (q / np.float32(_Q))


# For each dropped index, the kept component indices in order.
_KEEP = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]], dtype=np.intp)
