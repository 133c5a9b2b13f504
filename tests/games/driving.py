"""Helpers of the game tests: a keyboard the test drives, and ways to run and look at the game."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from sinewy.core import App
from sinewy.input import InputSource, Press, Release
from sinewy.render import Transform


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
    return sorted(e for e, _ in app.query(component))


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
    run_until(app, lambda: app.state(Screen) is Screen.PLAYING and aliens(app), 10)


def aliens(app: App) -> list[int]:
    """The aliens' entities, in order."""
    from invaders.world import Alien

    return entities(app, Alien)


def fleet(app: App) -> np.ndarray:
    """The aliens' positions (x, y), in entity order."""
    return np.array([body(app, alien)[:2] for alien in aliens(app)]).reshape(-1, 2)


def body(app: App, entity: int) -> np.ndarray:
    """Where ``entity`` is (its Transform's position, x y z)."""
    return app.get(entity, Transform).position


def place(app: App, entity: int, x: float, y: float | None = None) -> None:
    """Move a body (the cannon, a bomb) to ``x`` (and ``y``)."""
    from invaders.world import Body

    transform = app.get(entity, Transform)
    now = transform.position
    transform.position = (x, now[1] if y is None else y, now[2])
    app.get(entity, Body).checked = transform.position


def playing(invaders: Callable[..., App], **options) -> tuple[App, Keys]:
    """A game of the ``invaders`` fixture (``options`` its) started from its title, and the
    keys that drive it."""
    keys = Keys()
    app = invaders(keys, **options)
    start_game(app, keys)
    return app, keys


def thin_out(app: App, alive: int) -> None:
    """Despawn aliens until ``alive`` are left."""
    for alien in aliens(app)[: max(len(aliens(app)) - alive, 0)]:
        app.despawn(alien)
