"""The clock of a replay: the frame times a recording kept, so that every frame runs the same
fixed steps as when it was recorded (``App(clock=...)`` or ``app.clock`` before startup)."""

from __future__ import annotations

import bisect


class ReplayClock:
    """Ticks the recorded frame times ``(first frame, dt)``; ``default`` before the first one."""

    def __init__(self, frame_dts: list[tuple[int, float]], default: float) -> None:
        if not default > 0:
            raise ValueError(f"ReplayClock: default dt must be > 0 seconds, got {default!r}")
        self._starts = [frame for frame, _ in frame_dts]
        self._dts = [dt for _, dt in frame_dts]
        self.default = default
        self.frame = 0

    def start(self) -> None:
        """Rewind to frame 0."""
        self.frame = 0

    def tick(self) -> float:
        """The next frame's seconds."""
        i = bisect.bisect_right(self._starts, self.frame) - 1
        self.frame += 1
        return self._dts[i] if i >= 0 else self.default
