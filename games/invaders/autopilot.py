"""A simple computer player, as an input source: each frame it looks at the game and presses
or releases the keys bound to ``left``, ``right`` and ``fire``, so the game reads it through
its action map like a person (and ``--record-input`` records it like one).

It starts a game from the title, shoots at the column nearest the cannon (at the saucer when
one flies), steps away from bombs falling close above it, and plays again after a game over.
"""

from __future__ import annotations

import numpy as np
from sinewy.core import App
from sinewy.input import ActionSource

from .world import (
    CANNON_RANGE,
    CANNON_Y,
    SAUCER_Y,
    SHIELD_XS,
    SHOT_SPEED,
    Body,
    Bomb,
    Cannon,
    Game,
    Saucer,
    Screen,
    Shields,
    Shot,
    alien_positions,
    position,
)

TITLE_WAIT = 45  # frames the title is shown before it plays
DANGER = (12.0, 70.0)  # a bomb this close sideways and this high above the cannon is dodged


class Autopilot(ActionSource):
    """Plays the game of ``app`` (see the module docstring)."""

    def decide(self) -> list[str]:
        app = self.app
        game = app.resource(Game)
        screen = app.state(Screen)
        tapped = self.control("fire") in self.held  # released for a frame between two shots
        if screen is not Screen.PLAYING:
            wait = TITLE_WAIT if screen is Screen.TITLE else 90
            return ["fire"] if game.steps > wait and not tapped else []
        cannon = app.single(Cannon, None)
        if cannon is None:
            return []
        x = float(position(app, cannon[0])[0])
        target = self._target(app, x)
        bombs = [position(app, bomb) for bomb, _ in app.query(Bomb)]
        danger = [float(b[0]) for b in bombs
                  if abs(b[0] - x) < DANGER[0] and b[1] - CANNON_Y < DANGER[1]]
        shooting = bool(app.query(Shot))
        if danger:  # step away, to the side with more room
            away = x - float(np.mean(danger))
            room_left, room_right = x - CANNON_RANGE[0], CANNON_RANGE[1] - x
            right = away > 0 if min(room_left, room_right) > DANGER[0] else room_right > room_left
            return ["right" if right else "left"]
        keys = []
        if target is not None and abs(target - x) > 1:
            keys.append("right" if target > x else "left")
        if target is not None and abs(target - x) <= 3 and not shooting and not tapped:
            keys.append("fire")
        return keys

    @staticmethod
    def _target(app: App, x: float) -> float | None:
        """Where to shoot from: ahead of the saucer, else under the nearest column of aliens
        that no shield covers."""
        saucers = app.query(Saucer)
        if saucers:
            saucer = saucers[0][0]
            sx, vx = float(position(app, saucer)[0]), float(app.get(saucer, Body).velocity[0])
            lead = sx + vx * (SAUCER_Y - CANNON_Y) / SHOT_SPEED
            if CANNON_RANGE[0] <= lead <= CANNON_RANGE[1]:
                return lead
        aliens = alien_positions(app)
        if not len(aliens):
            return None
        columns = np.unique(np.round(aliens[:, 0]))
        clear = [c for c in columns if not covered(app.resource(Shields), c)]
        candidates = np.array(clear) if clear else columns
        return float(candidates[np.argmin(np.abs(candidates - x))])


def covered(shields: Shields, x: float) -> bool:
    """Whether a shot fired from ``x`` would hit a shield."""
    width = shields.grids.shape[2]
    for grid, centre in zip(shields.grids, SHIELD_XS, strict=True):
        column = int(np.floor(x - 1 - (centre - width / 2)))
        if 0 <= column < width and grid[:, column].any():
            return True
    return False
