"""Frame clocks: where the App's frame time comes from.

A clock's ``tick()`` returns the seconds since the previous tick (the first tick after ``start()``
counts from ``start()``). Headless runs use ``FixedClock`` so that they are deterministic;
windowed runs use ``RealClock``.
"""

from __future__ import annotations

import time
from typing import Protocol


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
