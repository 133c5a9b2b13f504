"""Where a frame's time goes: the App times each system and each stage while ``app.profile``
holds a ``FrameProfile`` (``None``, the default, costs nothing). The last ``window`` frames are
kept in preallocated arrays, so a long run's profile stays the same size. The profile plugin
(``sinewy-profile``) turns it on for ``sinewy run --profile`` and its live overlay."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

#: Frames kept by default: ten seconds at 60 frames a second.
WINDOW = 600


@dataclass(frozen=True)
class ProfileRow:
    """One line of a profile: a stage (``system`` empty) or a system in it, with its mean and
    95th percentile wall time per frame in milliseconds and its share of the mean frame."""

    stage: str
    system: str
    plugin: str
    mean_ms: float
    p95_ms: float
    share: float


class FrameProfile:
    """Wall time per frame of each (stage, system), and of the whole frame, over the last
    ``window`` frames. A system in UPDATE counts all of its fixed steps in a frame."""

    def __init__(self, window: int = WINDOW) -> None:
        if window < 1:
            raise ValueError(f"FrameProfile: window must be >= 1, got {window}")
        self.window = window
        self.frames = 0  # frames measured in all
        self.frame_seconds = np.zeros(window)
        self._keys: dict[tuple[str, str, str], int] = {}
        self._seconds = np.zeros((0, window))
        self._start = 0.0
        self.in_frame = False  # STARTUP and SHUTDOWN run outside frames: not counted

    def begin_frame(self) -> None:
        """Start a frame: its row of every key starts at 0."""
        self._seconds[:, self.frames % self.window] = 0.0
        self.in_frame = True
        self._start = time.perf_counter()

    def end_frame(self) -> None:
        """End the frame begun last."""
        self.frame_seconds[self.frames % self.window] = time.perf_counter() - self._start
        self.in_frame = False
        self.frames += 1

    def add(self, stage: str, system: str, plugin: str, seconds: float) -> None:
        """Count ``seconds`` of ``system`` (in ``stage``, added by ``plugin``) in this frame."""
        if not self.in_frame:
            return
        key = (stage, system, plugin)
        row = self._keys.get(key)
        if row is None:
            row = self._keys[key] = len(self._keys)
            self._seconds = np.vstack([self._seconds, np.zeros((1, self.window))])
        self._seconds[row, self.frames % self.window] += seconds

    def rows(self) -> list[ProfileRow]:
        """Each stage in run order followed by its systems, slowest first."""
        kept = min(self.frames, self.window)
        if not kept:
            return []
        seconds = self._seconds[:, :kept] * 1e3
        frame_mean = float(self.frame_seconds[:kept].mean()) * 1e3 or 1.0
        stages: dict[str, list[int]] = {}
        for (stage, _, _), row in self._keys.items():
            stages.setdefault(stage, []).append(row)
        found = []
        for stage, members in stages.items():
            total = seconds[members].sum(axis=0)
            found.append(ProfileRow(stage, "", "", float(total.mean()),
                                    float(np.percentile(total, 95)), total.mean() / frame_mean))
            keys = {row: key for key, row in self._keys.items()}
            for row in sorted(members, key=lambda r: -seconds[r].mean()):
                _, system, plugin = keys[row]
                found.append(ProfileRow(stage, system, plugin, float(seconds[row].mean()),
                                        float(np.percentile(seconds[row], 95)),
                                        seconds[row].mean() / frame_mean))
        return found

    def frame_ms(self) -> tuple[float, float]:
        """Mean and 95th percentile of the whole frame, in milliseconds."""
        kept = self.frame_seconds[:min(self.frames, self.window)] * 1e3
        return (float(kept.mean()), float(np.percentile(kept, 95))) if len(kept) else (0.0, 0.0)

    def table(self) -> str:
        """The profile as text: a header with the frame, then one line per stage and system."""
        mean, p95 = self.frame_ms()
        kept = min(self.frames, self.window)
        lines = [f"profile of the last {kept} frames: {mean:.3f} ms a frame (p95 {p95:.3f} ms)",
                 f"{'stage / system':<58} {'plugin':<10} {'mean ms':>9} {'p95 ms':>9} "
                 f"{'share':>6}"]
        for row in self.rows():
            name = row.stage if not row.system else f"  {row.system}"
            lines.append(f"{name[:58]:<58} {row.plugin[:10]:<10} {row.mean_ms:>9.3f} "
                         f"{row.p95_ms:>9.3f} {row.share:>6.1%}")
        return "\n".join(lines)
