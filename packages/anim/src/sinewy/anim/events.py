"""Named times on clips, and counting how often playback crosses them.

A step from time ``t0`` by ``step`` s (unwrapped: it may pass the end of a looping clip many
times, or go backwards) crosses an event at ``e`` once for each ``e + k * duration`` in
``(t0, t0 + step]`` going forward and in ``[t0 + step, t0)`` going backward: arriving at an
event counts, leaving it does not, so every crossing is counted exactly once over any sequence
of steps. A clip that does not loop has only ``k = 0``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class AnimEvent:
    """Sent as an App event (``app.read(AnimEvent)``) when playback crosses a named clip time:
    ``name`` on ``clip`` at ``time`` s, crossed ``count`` times this frame (more than once only
    when a frame's step spans whole loops), by character ``index`` of ``player`` (its
    ``animator``)."""

    name: str
    clip: str
    time: float
    count: int
    index: int
    animator: Any
    player: Any


def crossings(t0: np.ndarray, step: np.ndarray, event: float, duration: float, *,
              loop: bool) -> np.ndarray:
    """How many times each step crosses ``event`` (int ``(M,)``; see the module)."""
    t1 = t0 + step
    if not loop or duration <= 0:
        if not loop:
            t1 = np.clip(t1, 0.0, duration)
        forward = (t0 < event) & (event <= t1)
        backward = (t1 <= event) & (event < t0)
        return (forward | backward).astype(np.int64)
    ahead = np.floor((t1 - event) / duration) - np.floor((t0 - event) / duration)
    behind = np.ceil((t0 - event) / duration) - np.ceil((t1 - event) / duration)
    return np.where(step >= 0, ahead, behind).astype(np.int64)
