"""``ProfilePlugin``: off until asked. ``--profile`` (or ``ProfilePlugin(table=True)``) prints
the frame profile when the run ends; ``--profile-overlay``, or F3 pressed in a game, shows it
live. Either turns on the App's own timing (``app.profile``, ``sinewy.core.profile``); the
plugin adds what render knows, the draw calls and the GPU time of each frame."""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass, field
from typing import Any

import esper
import numpy as np
from sinewy.core.app import App, Order, Stage, Window
from sinewy.core.plugin import Plugin, hookimpl
from sinewy.core.profile import WINDOW, FrameProfile

OVERLAY_EVERY = 0.5  # seconds of wall time between two updates of the overlay's text
OVERLAY_ROWS = 8  # the slowest systems the overlay lists
QUERIES = 3  # timer queries in flight: each is read two frames after it ended


@dataclass
class ProfileReport:
    """Resource: the draw calls and GPU milliseconds of the last ``window`` frames (NaN where
    the driver has no timer queries), beside the App's ``FrameProfile``."""

    window: int = WINDOW
    frames: int = 0
    draw_calls: np.ndarray = field(init=False)
    gpu_ms: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.draw_calls = np.zeros(self.window, np.int64)
        self.gpu_ms = np.full(self.window, np.nan)

    def add(self, draw_calls: int, gpu_ms: float) -> None:
        """Count one drawn frame."""
        self.draw_calls[self.frames % self.window] = draw_calls
        self.gpu_ms[self.frames % self.window] = gpu_ms
        self.frames += 1

    def summary(self) -> str:
        """One line: draw calls per frame, and GPU time where it was measured."""
        kept = min(self.frames, self.window)
        if not kept:
            return "no frame was drawn"
        gpu = self.gpu_ms[:kept][~np.isnan(self.gpu_ms[:kept])]
        timed = (f"GPU {gpu.mean():.3f} ms a frame (p95 {np.percentile(gpu, 95):.3f} ms)"
                 if len(gpu) else "GPU time not measured (--profile-gpu, where GL has timer "
                 "queries)")
        return f"{self.draw_calls[:kept].mean():.1f} draw calls a frame; {timed}"


class ProfilePlugin(Plugin):
    """The profile table and overlay. ``table``: print the profile at shutdown; ``overlay``:
    show it from the first frame; ``gpu``: time each frame's drawing with GL timer queries
    (reading one makes a software rasteriser such as llvmpipe draw the queued frame right then,
    so its time moves into the system that reads it: off unless asked); ``key``: the key that
    toggles the overlay (with sinewy-input); ``window``: frames kept."""

    name = "profile"
    distribution = "sinewy-profile"

    def __init__(self, *, table: bool = False, overlay: bool = False, gpu: bool = False,
                 key: str = "f3", window: int = WINDOW) -> None:
        self.table, self.overlay, self.gpu = table, overlay, gpu
        self.key, self.window = key, window
        self._text: Any = None
        self._shown_at = -math.inf
        self._queries: list[Any] | None = None  # a ring of GL timer queries; [] without them
        self._timed = 0  # frames whose drawing a query timed

    @hookimpl
    def sinewy_run_options(self, parser: argparse.ArgumentParser) -> None:
        group = parser.add_argument_group("profile")
        group.add_argument("--profile", action="store_true",
                           help="print the time of every stage and system when the run ends")
        group.add_argument("--profile-overlay", action="store_true",
                           help="show the profile live over the game (F3 toggles it)")
        group.add_argument("--profile-gpu", action="store_true",
                           help="also time each frame's drawing with GL timer queries")

    @hookimpl
    def sinewy_configure(self, app: App, options: argparse.Namespace) -> None:
        self.table = self.table or bool(getattr(options, "profile", False))
        self.overlay = self.overlay or bool(getattr(options, "profile_overlay", False))
        self.gpu = self.gpu or bool(getattr(options, "profile_gpu", False))
        self._measure(app)

    @hookimpl
    def sinewy_build(self, app: App) -> None:
        app.insert_resource(ProfileReport(self.window))
        self._measure(app)
        app.add_system(self._toggle, Stage.INPUT, order=Order.EARLY)
        app.add_system(self._begin_gpu, Stage.RENDER, order=Order.FIRST)
        app.add_system(self._show, Stage.RENDER, order=Order.EARLY)  # before fonts lay out

    @hookimpl
    def sinewy_shutdown(self, app: App) -> None:
        self._end_gpu(app)
        if self.table and app.profile is not None:
            print(app.profile.table())
            print(f"render: {app.resource(ProfileReport).summary()}; "
                  f"{sum(1 for _ in esper.get_entities())} entities")

    def _measure(self, app: App) -> None:
        if (self.table or self.overlay) and app.profile is None:
            app.profile = FrameProfile(self.window)

    # systems

    def _toggle(self, app: App) -> None:
        """INPUT: the last frame's draw calls and GPU time; the overlay key."""
        self._end_gpu(app)
        try:
            from sinewy.input.state import InputState
        except ImportError:
            return
        if app.has_resource(InputState) and app.resource(InputState).pressed(self.key):
            self.overlay = not self.overlay
            self._measure(app)
            self._shown_at = -math.inf

    def _begin_gpu(self, app: App) -> None:
        """RENDER (first): a GL timer query begins around this frame's drawing and present."""
        renderer = _renderer(app)
        if not self.gpu or app.profile is None or renderer is None or self._queries == []:
            return
        if self._queries is None:
            try:
                self._queries = [renderer.context.ctx.query(time=True) for _ in range(QUERIES)]
            except Exception:  # a driver without ARB_timer_query
                self._queries = []
                return
        self._queries[self._timed % QUERIES].__enter__()
        self._timed += 1

    def _end_gpu(self, app: App) -> None:
        """The frame drawn last: its draw calls, and the GPU time of the query ended
        ``QUERIES - 1`` frames ago (read late, so that reading it does not wait for the GPU)."""
        if app.profile is None or not app.has_resource(ProfileReport):
            return
        renderer = _renderer(app)
        if renderer is None:
            return
        gpu = np.nan
        if self._queries and self._timed:
            self._queries[(self._timed - 1) % QUERIES].__exit__(None, None, None)
            if self._timed >= QUERIES:
                gpu = self._queries[self._timed % QUERIES].elapsed / 1e6
        app.resource(ProfileReport).add(renderer.draw_calls, gpu)

    def _show(self, app: App) -> None:
        """RENDER: twice a second, the overlay's text (made when first shown)."""
        if not self.overlay or app.profile is None:
            if self._text is not None and self._text.text:
                self._text.text = ""  # hidden
            return
        now = time.perf_counter()
        if now - self._shown_at < OVERLAY_EVERY:
            return
        self._shown_at = now
        if self._text is None:
            self._text = _spawn_text(app)
            if self._text is None:
                return
        self._text.text = overlay_text(app)
        window = app.resource(Window)
        self._text.position = (4.0, window.height - 4.0)


def overlay_text(app: App) -> str:
    """The overlay's lines: the frame, the draws, the stages and the slowest systems."""
    profile = app.profile
    mean, p95 = profile.frame_ms()
    rows = profile.rows()
    lines = [f"FRAME {mean:.2f} MS (P95 {p95:.2f})  {app.time.fps:.0f} FPS  "
             f"{sum(1 for _ in esper.get_entities())} ENTITIES",
             app.resource(ProfileReport).summary().upper()]
    lines += [f"{r.stage:<10} {r.mean_ms:7.2f} MS {r.share:6.1%}" for r in rows if not r.system]
    slowest = sorted((r for r in rows if r.system), key=lambda r: -r.mean_ms)[:OVERLAY_ROWS]
    lines += [f"  {r.system.rsplit('.', 1)[-1][:32]:<32} {r.mean_ms:7.2f} MS" for r in slowest]
    return "\n".join(lines)


def _renderer(app: App) -> Any:
    try:
        from sinewy.render.system import Renderer
    except ImportError:
        return None
    return app.resource(Renderer) if app.has_resource(Renderer) else None


def _spawn_text(app: App) -> Any:
    """The overlay's ``Text`` over everything (a 2D camera of its own), or None without fonts."""
    try:
        from sinewy.fonts import Text
        from sinewy.render import Camera2D
    except ImportError:
        return None
    text = Text("", anchor="top", color=(1.0, 1.0, 0.6, 0.9))
    app.spawn(Camera2D(clear_color=None, order=1 << 30))
    app.spawn(text)
    return text
