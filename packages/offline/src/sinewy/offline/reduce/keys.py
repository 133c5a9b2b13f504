"""Key selection: which frames of a track to keep so that the runtime's interpolation between
the kept (already quantised) values stays within each frame's tolerance of the raw values.

From every frame, spans of growing length are tested at once (all frames whose shorter spans
passed, all their inner frames, one batch per length), giving each frame its reach; the keys are
the greedy walk from frame 0 along the reaches. The work is linear in the frames (at most
``sum(SPANS)`` interpolations per frame).
"""

from __future__ import annotations

import numpy as np
from sinewy.core.tracks import interpolate

#: The span lengths (frames from one key to the next) tried.
SPANS = (2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64)


def value_errors(got: np.ndarray, want: np.ndarray, rotation: bool) -> np.ndarray:
    """Euclidean distance between rows of values (rotations: to the nearer of ``±want``)."""
    gap = got - want
    gap = np.einsum("...i,...i->...", gap, gap)
    if rotation:
        other = got + want
        gap = np.minimum(gap, np.einsum("...i,...i->...", other, other))
    return np.sqrt(gap)


def reaches(stored: np.ndarray, raw: np.ndarray, tolerance: np.ndarray, rotation: bool
            ) -> np.ndarray:
    """Per frame, the longest of ``SPANS`` (1 when none) over which interpolating between
    ``stored`` values (float32, the decoded keys) stays within ``tolerance`` of ``raw`` at every
    inner frame, every shorter one of ``SPANS`` passing too."""
    frames = len(raw)
    reach = np.ones(frames, np.int64)
    alive = np.arange(frames - 1)
    for span in SPANS:
        alive = alive[alive + span < frames]
        if not len(alive):
            break
        alive = alive[_within(stored, raw, tolerance, rotation, alive, span)]
        reach[alive] = span
    return reach


def _within(stored: np.ndarray, raw: np.ndarray, tolerance: np.ndarray, rotation: bool,
            starts: np.ndarray, span: int) -> np.ndarray:
    """Whether the span of ``span`` frames from each of ``starts`` keeps the tolerance."""
    inner = np.arange(1, span)
    t = (inner / span).astype(np.float32)
    got = interpolate(stored[starts, None, :], stored[starts + span, None, :], t[None, :],
                      rotation=rotation)
    at = starts[:, None] + inner[None, :]
    return np.all(value_errors(got, raw[at], rotation) <= tolerance[at], axis=1)


def select(stored: np.ndarray, raw: np.ndarray, tolerance: np.ndarray, rotation: bool
           ) -> np.ndarray:
    """Key frames: frame 0, then from each key as far as its reach goes (a reach never passes
    the last frame, which is so always a key)."""
    reach = reaches(stored, raw, tolerance, rotation).tolist()
    last = len(raw) - 1
    keys = [0]
    at = 0
    while at < last:
        at += reach[at]
        keys.append(at)
    return np.array(keys, dtype=np.int64)
