"""Frame clocks: where the App's frame time comes from, and ``Time``, the clock as systems see it.

A clock's ``tick()`` returns the seconds since the previous tick (the first tick after ``start()``
counts from ``start()``). Headless runs use ``FixedClock`` so that they are deterministic;
windowed runs use ``RealClock``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Protocol

_FPS_WINDOW = 0.5  # seconds of wall time that one fps reading averages over


@dataclass
class Time:
    """The clock as systems see it (a resource, also ``app.time``).

    ``dt``: seconds of the current frame; ``fixed_dt``: seconds of one UPDATE step (UPDATE
    systems advance by this); ``elapsed``: clock seconds since startup; ``frame``: index of the
    current frame (after a run: frames run); ``step``: fixed steps run so far; ``frame_steps``:
    steps in the current frame; ``alpha``: leftover fraction of a step in [0, 1) for render
    interpolation; ``fps``: frames per second of real (wall) time over the last completed half
    second (0 before), the rate the game runs at, headless too, whatever the clock says.
    """

    fixed_dt: float = 1 / 60
    dt: float = 0.0
    elapsed: float = 0.0
    frame: int = 0
    step: int = 0
    frame_steps: int = 0
    alpha: float = 0.0
    fps: float = 0.0
    _fps_frames: int = field(default=0, repr=False, compare=False)
    _fps_time: float = field(default=0.0, repr=False, compare=False)

    def count_fps(self) -> None:
        """Count a frame; ``fps`` is updated every half second of wall time."""
        now = time.perf_counter()
        if not self._fps_time:
            self._fps_time = now
            return
        self._fps_frames += 1
        if now - self._fps_time >= _FPS_WINDOW:
            self.fps = self._fps_frames / (now - self._fps_time)
            self._fps_frames, self._fps_time = 0, now


class Clock(Protocol):
    """Anything with ``start()`` and ``tick() -> seconds``."""

    def start(self) -> None:
        """Called once, when the App has started up (the first frame counts from here)."""

    def tick(self) -> float:
        """Seconds since the previous tick (or since ``start()``), called once per frame."""


class FixedClock:
    """Every frame lasts exactly ``dt`` seconds: one fixed step per frame, exactly repeatable."""

    def __init__(self, dt: float) -> None:
        if not dt > 0:
            raise ValueError(f"FixedClock: dt must be > 0 seconds, got {dt!r}")
        self.dt = dt

    def start(self) -> None:
        """Nothing to do: the fixed clock does not look at the wall."""

    def tick(self) -> float:
        """Always ``dt``."""
        return self.dt


class RealClock:
    """Wall time from ``time.perf_counter``."""

    def __init__(self) -> None:
        self._last = time.perf_counter()

    def start(self) -> None:
        """Count the first frame from now."""
        self._last = time.perf_counter()

    def tick(self) -> float:
        """Wall seconds since the previous tick."""
        now = time.perf_counter()
        dt, self._last = now - self._last, now
        return dt
