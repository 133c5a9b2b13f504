"""What happens where things meet (``Stage.COLLISION``, after the collision plugin found the
overlapping spheres): each pair is checked on the ink of the two sprites (a projectile's box
swept over its way since the last check), and shields are hit pixel by pixel, eroding where
the shot or bomb struck."""

from __future__ import annotations

import numpy as np
from sinewy.collision import Collisions
from sinewy.core import App, DespawnOnExit
from sinewy.fonts import Text
from sinewy.render import Sprite, Transform

from . import art
from .play import kill_cannon
from .sounds import play, stop
from .world import (
    ALIEN_COLORS,
    BOMB_COLOR,
    SAUCER_COLOR,
    Alien,
    Body,
    Bomb,
    Cannon,
    Fade,
    Game,
    Saucer,
    Screen,
    Shield,
    Shields,
    Shot,
    spawn_effect,
)

ROLES = (Shot, Bomb, Alien, Saucer, Shield, Cannon, None)  # the order a pair is named in
BOXES = {art.FRAMES[name]: art.ink_box(name) for name in art.ART}
SHIELD_BOX = (-art.SHIELD_SIZE[0] / 2, -art.SHIELD_SIZE[1] / 2, *map(float, art.SHIELD_SIZE))
DENTS = {Shot: art.bits((".#.", "###", "###", ".#."), "shot dent"),
         Bomb: art.bits(("#.#..", ".###.", "#####", ".###.", "#.#.#"), "bomb dent")}


def resolve_hits(app: App) -> None:
    """Every pair the collision plugin reports this frame, in its order; then every body's
    position is where its next sweep starts."""
    collisions = app.resource(Collisions)
    gone: set[int] = set()
    for a, b in collisions.pairs.tolist():
        if a in gone or b in gone:
            continue
        roles = sorted((_role(app, a), _role(app, b)))  # (role index, entity), in ROLES order
        handler = HANDLERS.get((ROLES[roles[0][0]], ROLES[roles[1][0]]))
        if handler is not None:
            gone |= handler(app, roles[0][1], roles[1][1])
    for _, (transform, body) in app.query(Transform, Body):
        body.checked = transform.position
    app.resource(Shields).redraw()


def _role(app: App, entity: int) -> tuple[int, int]:
    """(index in ROLES, entity); a collider that is none of the game's (another plugin's) has
    the index past them, in no handler's pair."""
    for index, role in enumerate(ROLES):
        if role is not None and app.get(entity, role, None) is not None:
            return index, entity
    return len(ROLES), entity


def box(app: App, entity: int, *, swept: bool = False) -> tuple[float, float, float, float]:
    """The entity's ink as (x0, y0, x1, y1); ``swept``: over its way since the last check."""
    if app.get(entity, Shield, None) is not None:
        left, bottom, width, height = SHIELD_BOX
    else:
        left, bottom, width, height = BOXES[app.get(entity, Sprite).frame]
    x, y = np.round(app.get(entity, Transform).position[:2])
    x0, y0 = x + left, y + bottom
    x1, y1 = x0 + width, y0 + height
    if swept:
        cx, cy = np.round(app.get(entity, Body).checked[:2])
        x0, y0 = min(x0, cx + left), min(y0, cy + bottom)
        x1, y1 = max(x1, cx + left + width), max(y1, cy + bottom + height)
    return float(x0), float(y0), float(x1), float(y1)


def _overlap(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _centre(app: App, entity: int) -> tuple[float, float]:
    x0, y0, x1, y1 = box(app, entity)
    return (x0 + x1) / 2, (y0 + y1) / 2


def shot_alien(app: App, shot: int, alien: int) -> set[int]:
    if not _overlap(box(app, shot, swept=True), box(app, alien)):
        return set()
    kind = app.get(alien, Alien).kind
    centre = _centre(app, alien)
    spawn_effect(app, "pop", centre, 16, ALIEN_COLORS[kind])
    app.resource(Game).add_points(Alien(kind).points)
    app.despawn(shot)
    app.despawn(alien)
    play(app, "hit", centre[0])
    return {shot, alien}


def shot_bomb(app: App, shot: int, bomb: int) -> set[int]:
    if not _overlap(box(app, shot, swept=True), box(app, bomb, swept=True)):
        return set()
    spawn_effect(app, "burst", _centre(app, bomb), 12, BOMB_COLOR)
    app.despawn(shot)
    app.despawn(bomb)
    return {shot, bomb}


def shot_saucer(app: App, shot: int, saucer: int) -> set[int]:
    if not _overlap(box(app, shot, swept=True), box(app, saucer)):
        return set()
    game = app.resource(Game)
    found = app.get(saucer, Saucer)
    x, y = _centre(app, saucer)
    spawn_effect(app, "saucer_pop", (x, y), 24, SAUCER_COLOR)
    app.spawn(Text(str(found.points), position=(x, y - 12), align="center", anchor="middle",
                   color=SAUCER_COLOR), Fade(60), DespawnOnExit(Screen.PLAYING))
    game.add_points(found.points)
    stop(app, found.voice)
    app.despawn(shot)
    app.despawn(saucer)
    play(app, "saucer_hit", x)
    return {shot, saucer}


def bomb_cannon(app: App, bomb: int, cannon: int) -> set[int]:
    if not _overlap(box(app, bomb, swept=True), box(app, cannon)):
        return set()
    app.despawn(bomb)
    kill_cannon(app)
    return {bomb, cannon}


def alien_cannon(app: App, alien: int, cannon: int) -> set[int]:
    if not _overlap(box(app, alien), box(app, cannon)):
        return set()
    kill_cannon(app, invaded=True)
    return {cannon}


def projectile_shield(app: App, projectile: int, shield: int) -> set[int]:
    """A shot or bomb meets the first inked pixel on its way through the shield: the shield
    loses a dent of pixels there and the projectile is gone."""
    shields = app.resource(Shields)
    grid = shields.grids[app.get(shield, Shield).index]
    role = Shot if app.get(projectile, Shot, None) is not None else Bomb
    rows, columns = _cells(grid, box(app, projectile, swept=True), box(app, shield))
    if not len(rows) or not len(columns):
        return set()
    hit_rows = np.flatnonzero(grid[np.ix_(rows, columns)].any(axis=1))
    if not len(hit_rows):
        return set()
    # a shot flies up (meets the lowest row first, the grid's top row being 0), a bomb down
    row = rows[hit_rows[-1] if role is Shot else hit_rows[0]]
    column = columns[np.flatnonzero(grid[row, columns])[0]]
    erode(grid, row, column, DENTS[role])
    shields.changed = True
    app.despawn(projectile)
    return {projectile}


def alien_shield(app: App, alien: int, shield: int) -> set[int]:
    """An alien marching over a shield wipes out the pixels under it."""
    shields = app.resource(Shields)
    grid = shields.grids[app.get(shield, Shield).index]
    rows, columns = _cells(grid, box(app, alien), box(app, shield))
    if len(rows) and len(columns) and grid[np.ix_(rows, columns)].any():
        grid[np.ix_(rows, columns)] = False
        shields.changed = True
    return set()


def _cells(grid: np.ndarray, inner: tuple[float, ...], outer: tuple[float, ...]
           ) -> tuple[np.ndarray, np.ndarray]:
    """The rows (top first) and columns of a shield's ``grid`` (whose box is ``outer``) that the
    box ``inner`` covers."""
    height, width = grid.shape
    c0 = max(int(np.floor(inner[0] - outer[0])), 0)
    c1 = min(int(np.ceil(inner[2] - outer[0])), width)
    r0 = max(int(np.floor(outer[3] - inner[3])), 0)
    r1 = min(int(np.ceil(outer[3] - inner[1])), height)
    return np.arange(r0, r1), np.arange(c0, c1)


def erode(grid: np.ndarray, row: int, column: int, dent: np.ndarray) -> None:
    """Clear the pixels of ``dent`` centred on ``(row, column)`` of ``grid`` (clipped)."""
    height, width = dent.shape
    top, left = row - height // 2, column - width // 2
    r0, c0 = max(top, 0), max(left, 0)
    r1, c1 = min(top + height, grid.shape[0]), min(left + width, grid.shape[1])
    if r0 < r1 and c0 < c1:
        grid[r0:r1, c0:c1] &= ~dent[r0 - top:r1 - top, c0 - left:c1 - left]


HANDLERS = {
    (Shot, Alien): shot_alien,
    (Shot, Bomb): shot_bomb,
    (Shot, Saucer): shot_saucer,
    (Shot, Shield): projectile_shield,
    (Bomb, Shield): projectile_shield,
    (Bomb, Cannon): bomb_cannon,
    (Alien, Shield): alien_shield,
    (Alien, Cannon): alien_cannon,
}
