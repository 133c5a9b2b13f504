"""What the game is made of: the screens (game states), the rules' numbers, the components,
the ``Game`` resource, and the functions that spawn things.

The playfield is 224 x 256 world units (one unit one art pixel), origin bottom-left, y up.
Each thing of a wave (an alien, the cannon, its shot, a bomb, the saucer, a shield) has one
``Transform``, which places its sprite (rounded to whole pixels) and its collider; the things
that move by themselves have a ``Body`` (their velocity in units per step).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np
from sinewy.collision import Collider
from sinewy.core import App, DespawnOnExit
from sinewy.render import Sprite, SpriteSheet, Texture, Transform

from . import art


class Screen(enum.Enum):
    """The game's states: the title, a wave being played, the game over screen."""

    TITLE = enum.auto()
    PLAYING = enum.auto()
    GAME_OVER = enum.auto()


WIDTH, HEIGHT = 224, 256
CANNON_Y = 28
CANNON_RANGE = (16, WIDTH - 16)
GROUND_Y = 18
SHIELD_Y = 52
SHIELD_XS = (40, 85, 139, 184)
SAUCER_Y = 216
FLIGHT = (-16.0, WIDTH + 16.0)  # where the saucer appears and leaves
FLIGHT_STEPS = FLIGHT[1] - FLIGHT[0]
TOP_Y = 184  # the fleet's top row in the first wave
WAVE_DROP = 8  # each wave starts this much lower...
WAVE_DROPS = 6  # ...up to this many times
COLUMNS, ROWS = 11, 5
SPACING = (16, 16)
ROW_KINDS = (0, 1, 1, 2, 2)  # alien kind of each row, top first (art.ALIEN_KINDS)
POINTS = (30, 20, 10)
MARCH_DX = 2
STEP_DOWN = 8
EDGE = 8  # the fleet turns where an alien's ink comes this close to a side
SHOT_SPEED = 4.0
BOMB_SPEED = 1.5
MAX_BOMBS = 3
BOMB_RELOAD = 40  # steps between bombs
CANNON_SPEED = 1.0
SAUCER_SPEED = 1.0
SAUCER_EVERY = 1200  # steps between saucers
SAUCER_MIN_ALIENS = 8
SAUCER_POINTS = (50, 100, 150, 300)
LIVES = 3
EXTRA_LIFE_AT = 1500
DYING_STEPS = 90
WAVE_PAUSE = 60  # steps between a cleared wave and the next
START_PAUSE = 45  # steps before a wave marches

# collision layers: what each thing is, and (in its Collider's mask) what it meets
CANNON, SHOT, ALIEN, BOMB, SHIELD, SAUCER = (1 << n for n in range(6))
MASKS = {
    CANNON: BOMB | ALIEN,
    SHOT: ALIEN | BOMB | SHIELD | SAUCER,
    ALIEN: SHOT | SHIELD | CANNON,
    BOMB: CANNON | SHOT | SHIELD,
    SHIELD: SHOT | BOMB | ALIEN,
    SAUCER: SHOT,
}

GREEN = (0.35, 1.0, 0.45, 1.0)
ALIEN_COLORS = ((1.0, 0.4, 0.9, 1.0), (0.35, 0.9, 1.0, 1.0), (0.85, 1.0, 0.35, 1.0))
SAUCER_COLOR = (1.0, 0.3, 0.25, 1.0)
BOMB_COLOR = (1.0, 0.85, 0.55, 1.0)
WHITE = (1.0, 1.0, 1.0, 1.0)


def march_interval(alive: int) -> int:
    """Steps between two moves of the fleet: fewer aliens march faster."""
    return 1 + alive // 2


def wave_top(wave: int) -> float:
    """Where the top row of wave ``wave`` (0 first) starts: lower each wave, down to a floor."""
    return float(TOP_Y - WAVE_DROP * min(wave, WAVE_DROPS))


# components ---------------------------------------------------------------------------------


@dataclass
class Alien:
    kind: int  # 0 jelly, 1 bat, 2 mushroom

    @property
    def points(self) -> int:
        return POINTS[self.kind]

    @property
    def frame(self) -> int:
        """The sheet frame of its first pose (the second is the next frame)."""
        return art.FRAMES[f"{art.ALIEN_KINDS[self.kind]}0"]


@dataclass
class Body:
    """A thing that moves by itself: ``velocity`` in units per step, and ``checked``, where it
    was at the last hit test (a hit is tested on its way since)."""

    velocity: np.ndarray
    checked: np.ndarray


@dataclass
class Cannon:
    """The player's cannon."""


@dataclass
class Shot:
    """The cannon's one shot."""


@dataclass
class Bomb:
    kind: str  # "zigzag" or "spike"


@dataclass
class Saucer:
    points: int
    voice: object = None  # its sound while it flies


@dataclass
class Shield:
    """A shield: its pixels are ``Shields.grids[index]``, drawn as frame ``index``."""

    index: int


@dataclass
class Shields:
    """Resource: the pixels of the shields (``(4, 16, 22)`` bool, top rows first), drawn from
    one texture of them side by side, made anew at the end of a frame where they changed."""

    grids: np.ndarray
    sprites: list[Sprite]
    changed: bool = False

    def sheet(self) -> SpriteSheet:
        pixels = np.concatenate([art.shield_pixels(grid) for grid in self.grids], axis=1)
        return SpriteSheet(Texture(pixels, filter="nearest", name="shields"), len(self.grids))

    def redraw(self) -> None:
        if self.changed:
            sheet = self.sheet()
            for shield_sprite in self.sprites:
                shield_sprite.sheet = sheet
            self.changed = False


@dataclass
class Fade:
    """A short-lived effect (an explosion): despawned after ``steps`` fixed steps."""

    steps: int


@dataclass
class Animation:
    """Cycle the sprite through ``frames``, ``period`` steps each."""

    frames: tuple[int, ...]
    period: int


# the game's state ---------------------------------------------------------------------------


@dataclass
class Game:
    """Resource: score, lives, the wave and its timers, and the game's random numbers (seeded,
    so that a replay of the same input plays the same game)."""

    hi_score: int = 0
    score: int = 0
    lives: int = LIVES
    wave: int = 0
    extra_life: bool = False
    shots_fired: int = 0
    seed: int = 1978
    rng: np.random.Generator = field(init=False)
    # the wave in progress
    direction: int = 1  # the fleet marches right (1) or left (-1)
    descend: bool = False  # the fleet's next move is a step down
    phase: int = 0  # the aliens' animation frame
    beat: int = 0  # the march's next note
    march_timer: int = 0
    bomb_timer: int = BOMB_RELOAD
    saucer_timer: int = SAUCER_EVERY
    pause: int = START_PAUSE  # steps before the fleet moves (a wave's start)
    dying: int = 0  # steps left of the cannon's explosion
    cleared: int = 0  # steps left before the next wave
    invaded: bool = False
    steps: int = 0  # fixed steps of the screen in progress

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed)

    def new_game(self) -> None:
        self.score, self.lives, self.wave, self.extra_life = 0, LIVES, 0, False
        self.shots_fired = 0
        self.rng = np.random.default_rng(self.seed)

    def new_wave(self) -> None:
        self.direction, self.descend, self.phase, self.beat = 1, False, 0, 0
        self.march_timer, self.bomb_timer = 0, BOMB_RELOAD
        self.saucer_timer, self.pause = SAUCER_EVERY, START_PAUSE
        self.dying, self.cleared, self.invaded, self.steps = 0, 0, False, 0

    @property
    def active(self) -> bool:
        """Whether the fleet marches and bombs (not while the cannon explodes or between
        waves)."""
        return not (self.pause or self.dying or self.cleared or self.invaded)

    def add_points(self, points: int) -> None:
        self.score += points
        self.hi_score = max(self.hi_score, self.score)
        if not self.extra_life and self.score >= EXTRA_LIFE_AT:
            self.extra_life = True
            self.lives += 1


@dataclass
class Art:
    """Resource: the sprite sheet every game sprite is cut from."""

    sheet: SpriteSheet = field(default_factory=lambda: SpriteSheet(
        Texture(art.sheet_pixels(), filter="nearest", name="invaders"), art.COLUMNS,
        -(-len(art.ART) // art.COLUMNS)))


# spawning -----------------------------------------------------------------------------------


def sprite(app: App, frame: str, position: tuple[float, float], color=WHITE) -> Sprite:
    return Sprite(app.resource(Art).sheet, position=position, color=color,
                  frame=art.FRAMES[frame])


def spawn_body(app: App, role: object, frame: str, position: tuple[float, float],
               velocity: tuple[float, float], layer: int, color=WHITE, extra=()) -> int:
    """A moving thing of the wave: a Transform, a sprite, a collider on ``layer`` and a Body
    (and the components ``extra``)."""
    left, bottom, width, height = art.ink_box(frame)
    collider = Collider(float(np.hypot(width, height) / 2 + 1),
                        center=(left + width / 2, bottom + height / 2, 0.0),
                        layer=layer, mask=MASKS[layer])
    x, y = position
    body = Body(np.array((*velocity, 0), np.float32), np.array((x, y, 0), np.float32))
    return app.spawn(role, Transform((x, y, 0)), sprite(app, frame, position, color), collider,
                     body, DespawnOnExit(Screen.PLAYING), *extra)


def spawn_effect(app: App, frame: str, position: tuple[float, float], steps: int,
                 color=WHITE, animation: Animation | None = None) -> int:
    """An explosion or burst shown for ``steps`` steps where it happened (a sprite that does not
    move, placed by itself: no Transform, no collider)."""
    extra = () if animation is None else (animation,)
    return app.spawn(sprite(app, frame, position, color), Fade(steps),
                     DespawnOnExit(Screen.PLAYING), *extra)


def spawn_fleet(app: App, wave: int) -> None:
    """Five rows of eleven aliens, the top row at ``wave_top(wave)``."""
    top = wave_top(wave)
    left = WIDTH / 2 - (COLUMNS - 1) * SPACING[0] / 2
    for row, kind in enumerate(ROW_KINDS):
        name = art.ALIEN_KINDS[kind]
        left_ink, bottom, width, height = art.ink_box(f"{name}0")
        for column in range(COLUMNS):
            x, y = left + column * SPACING[0], top - row * SPACING[1]
            collider = Collider(float(np.hypot(width, height) / 2),
                                center=(left_ink + width / 2, bottom + height / 2, 0.0),
                                layer=ALIEN, mask=MASKS[ALIEN])
            app.spawn(Alien(kind), collider, DespawnOnExit(Screen.PLAYING),
                      sprite(app, f"{name}0", (x, y), ALIEN_COLORS[kind]), Transform((x, y, 0)))


def spawn_shields(app: App) -> None:
    """Four shields, fresh: the ``Shields`` resource holds their pixels."""
    width, height = art.SHIELD_SIZE
    shields = Shields(np.stack([art.shield_bits()] * len(SHIELD_XS)), [])
    sheet = shields.sheet()
    for index, x in enumerate(SHIELD_XS):
        shield_sprite = Sprite(sheet, position=(x, SHIELD_Y), color=GREEN, frame=index)
        shields.sprites.append(shield_sprite)
        app.spawn(Shield(index), shield_sprite, DespawnOnExit(Screen.PLAYING),
                  Collider(float(np.hypot(width, height) / 2), layer=SHIELD, mask=MASKS[SHIELD]),
                  Transform((x, SHIELD_Y, 0)))
    app.insert_resource(shields)


def spawn_cannon(app: App, x: float = CANNON_RANGE[0] + 8) -> int:
    return spawn_body(app, Cannon(), "cannon", (x, CANNON_Y), (0, 0), CANNON, GREEN)


def position(app: App, entity: int) -> np.ndarray:
    """Where ``entity`` is: its Transform's position (x, y, z)."""
    return app.get(entity, Transform).position


def alien_positions(app: App) -> np.ndarray:
    """The fleet's positions ``(A, 3)``, in entity order."""
    placed = sorted((entity, transform.position)
                    for entity, (_, transform) in app.query(Alien, Transform))
    return np.array([p for _, p in placed], np.float32).reshape(-1, 3)
