"""Helpers of the game tests: a keyboard the test drives, and ways to run and look at the game."""

from __future__ import annotations

from collections.abc import Callable

import esper
import numpy as np
from sinewy.core.app import App
from sinewy.input import InputSource, Press, Release


class Keys(InputSource):
    """An input source driven by the test: ``tap(key)`` presses it in the next frame and
    releases it in the one after; ``hold`` / ``let_go`` press and release it."""

    def __init__(self) -> None:
        self.queue: list[list] = []

    def tap(self, key: str) -> None:
        self.queue += [[Press(key)], [Release(key)]]

    def hold(self, key: str) -> None:
        self.queue.append([Press(key)])

    def let_go(self, key: str) -> None:
        self.queue.append([Release(key)])

    def poll(self, frame: int) -> list:
        return self.queue.pop(0) if self.queue else []


def run_until(app: App, done: Callable[[], bool], limit: int) -> int:
    """Run frames until ``done()``; returns how many ran (fails past ``limit``)."""
    for count in range(limit):
        if done():
            return count
        app.update()
    raise AssertionError(f"not done after {limit} frames")


def entities(app: App, component: type) -> list[int]:
    with app.use_world():
        return sorted(e for e, _ in esper.get_component(component))


def frame(app: App) -> np.ndarray:
    """The last rendered frame, rows bottom-up (row y is world y at one pixel per unit)."""
    from sinewy.render import Renderer

    renderer = app.resource(Renderer)
    with renderer.context.use():
        return renderer.read()[::-1]


def start_game(app: App, keys: Keys) -> None:
    """From the title: tap space and run until the wave is there."""
    from invaders.world import Screen

    app.update()
    keys.tap("space")
    run_until(app, lambda: app.state(Screen) is Screen.PLAYING and len(app.table("aliens")),
              10)


def fleet(app: App) -> np.ndarray:
    """The aliens' positions (x, y), a copy."""
    return np.asarray(app.table("aliens").position)[:, :2].copy()


def body(app: App, entity: int) -> np.ndarray:
    bodies = app.table("bodies")
    return np.asarray(bodies.position[bodies.row(entity)]).copy()


def place(app: App, entity: int, x: float, y: float | None = None) -> None:
    """Move a body (the cannon, a bomb) to ``x`` (and ``y``)."""
    bodies = app.table("bodies")
    row = bodies.row(entity)
    bodies.position[row, 0] = x
    if y is not None:
        bodies.position[row, 1] = y
    bodies.checked[row] = bodies.position[row]


def playing(invaders: Callable[..., App], **options) -> tuple[App, Keys]:
    """A game of the ``invaders`` fixture (``options`` its) started from its title, and the
    keys that drive it."""
    keys = Keys()
    app = invaders(keys, **options)
    start_game(app, keys)
    return app, keys


def thin_out(app: App, alive: int) -> None:
    """Despawn aliens until ``alive`` are left."""
    aliens = app.table("aliens")
    while len(aliens) > alive:
        app.despawn(int(aliens.entities[0]))
