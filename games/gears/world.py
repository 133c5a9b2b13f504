"""What the game is made of: its screens (game states), the rules' numbers and the ``Game``
resource. Units are metres and seconds, y up; every rule runs in fixed steps (UPDATE)."""

from __future__ import annotations

import enum
from dataclasses import dataclass


class Screen(enum.Enum):
    """The game's states: the title, a game being played, paused, the game over screen."""

    TITLE = enum.auto()
    PLAYING = enum.auto()
    PAUSED = enum.auto()
    GAME_OVER = enum.auto()


ROUND_SECONDS = 150.0  # the clock of one game
HEALTH = 5
GEAR_POINTS = 10
ROUND_BONUS = 100  # every gear of the level collected: they all come back
KNOCKOUT_POINTS = 25
START = (0.0, 0.05, 9.0)  # the hero's feet at the start of a game


@dataclass
class Game:
    """Resource: the score, the clock, the hero's health and the steps of the screen."""

    score: int = 0
    best: int = 0
    health: int = HEALTH
    time_left: float = ROUND_SECONDS
    rounds: int = 0  # times every gear was collected
    knockouts: int = 0
    hits_taken: int = 0
    steps: int = 0  # fixed steps since the screen began
    clock: float = 0.0  # seconds of play (the moving platforms keep their own: always on)

    def new_game(self) -> None:
        self.score, self.health, self.time_left = 0, HEALTH, ROUND_SECONDS
        self.rounds = self.knockouts = self.hits_taken = 0
        self.clock = 0.0

    def add(self, points: int) -> None:
        self.score += points
        self.best = max(self.best, self.score)

    @property
    def over(self) -> bool:
        return self.health <= 0 or self.time_left <= 0
