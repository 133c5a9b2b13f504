"""The rules of sinewy invaders, played over many frames with keys the test presses: the
march and its speed-up, one shot at a time, shields eroding where they are hit, waves starting
lower, and the screens as game states."""

from __future__ import annotations

import numpy as np
import pytest
from driving import (
    Keys,
    aliens,
    body,
    entities,
    fleet,
    frame,
    place,
    playing,
    run_until,
    start_game,
    thin_out,
)
from invaders import art
from invaders.world import BOMB, Body, Bomb, Cannon, Game, Screen, Shield, Shields, Shot, spawn_body
from sinewy.fonts import Text
from sinewy.input import PadAxes, PadConnect, Press, Release
from sinewy.render import Transform

pytestmark = pytest.mark.gl


def texts(app) -> list[str]:
    return sorted(t.text for t in app_components(app, Text))


def app_components(app, component) -> list:
    return [c for _, c in app.query(component)]


def moves(app, frames: int) -> list[tuple[int, float, float]]:
    """(frame, dx, dy) of each move of the fleet over ``frames`` frames."""
    found, before = [], fleet(app)
    for index in range(frames):
        app.update()
        now = fleet(app)
        if len(now) == len(before) and not np.array_equal(now, before):
            delta = now - before
            assert np.all(delta == delta[0]), "the fleet moves as one block"
            found.append((index, float(delta[0, 0]), float(delta[0, 1])))
        before = now
    return found


def disarm(app) -> None:
    """No cannon: nothing shoots, and no bomb can stop the march by hitting it."""
    for cannon in entities(app, Cannon):
        app.despawn(cannon)


def test_fleet_marches_faster_as_it_thins_out(invaders) -> None:
    app, _ = playing(invaders)
    disarm(app)
    gaps = {}
    for alive in (55, 30, 10, 1):
        thin_out(app, alive)
        found = moves(app, 240)
        frames = [f for f, _, _ in found]
        spacing = np.diff(frames)
        assert len(spacing) >= 3 and np.all(spacing == spacing[0]), (alive, frames)
        gaps[alive] = int(spacing[0])
        sideways = [dx for _, dx, dy in found if dy == 0]
        assert set(np.abs(sideways)) == {2.0}, found  # two units a move, either way
    assert gaps[55] > gaps[30] > gaps[10] > gaps[1], gaps
    assert gaps[1] <= 2, gaps  # the last alien runs
    assert gaps[55] >= 20, gaps
    # the documented rule, a step per frame: a move every 1 + alive // 2 steps
    assert gaps == {55: 28, 30: 16, 10: 6, 1: 1}, gaps


def test_fleet_steps_down_at_a_side_and_turns(invaders) -> None:
    app, _ = playing(invaders)
    disarm(app)
    thin_out(app, 6)  # a small fleet: it reaches the sides soon
    found = moves(app, 900)
    downs = [i for i, (_, dx, dy) in enumerate(found) if dy != 0]
    assert len(downs) >= 3, found
    for i in downs:
        assert found[i][1:] == (0.0, -8.0)
        before, after = found[i - 1][1], found[i + 1][1]
        assert before == -after != 0, (found[i - 1], found[i + 1])  # turned round
    # every move kept the aliens' ink (12 units wide) within 8 units of the sides (224 wide)
    xs = fleet(app)[:, 0]
    assert xs.min() - 6 >= 8 and xs.max() + 6 <= 224 - 8


def test_one_shot_on_screen_at_a_time(invaders) -> None:
    app, keys = playing(invaders)
    cannon = entities(app, Cannon)[0]
    place(app, cannon, 62)  # between two shields: the shots fly to the top or hit an alien
    game = app.resource(Game)
    seen: list[int] = []
    for index in range(400):
        if index % 3 == 0:
            keys.tap("space")  # far more often than a shot takes to land
        app.update()
        shots = entities(app, Shot)
        assert len(shots) <= 1, (index, shots)
        seen += [s for s in shots if s not in seen]
    assert len(seen) == game.shots_fired >= 5, (seen, game.shots_fired)
    assert game.score > 0  # some of them hit


def test_press_while_a_shot_flies_fires_nothing(invaders) -> None:
    app, keys = playing(invaders)
    place(app, entities(app, Cannon)[0], 62)
    keys.tap("space")
    run_until(app, lambda: entities(app, Shot), 5)
    shot = entities(app, Shot)
    keys.tap("space")
    app.update()
    app.update()
    assert entities(app, Shot) == shot and app.resource(Game).shots_fired == 1
    run_until(app, lambda: not entities(app, Shot), 120)
    keys.tap("space")
    run_until(app, lambda: entities(app, Shot), 5)
    assert app.resource(Game).shots_fired == 2


def green_pixels(app, x0: int, y0: int, x1: int, y1: int) -> int:
    """Pixels of the shields' green in a box of the last frame (224 x 256: a pixel a unit)."""
    region = frame(app)[y0:y1, x0:x1].astype(int)
    return int(((region[..., 1] > 200) & (region[..., 0] < 150)).sum())


def lowest_ink(grid: np.ndarray, column: int) -> int:
    """The bottom-most inked row of a column (rows top first), by a plain loop."""
    for row in range(grid.shape[0] - 1, -1, -1):
        if grid[row, column]:
            return row
    return -1


def test_shots_erode_a_shield_from_below_where_they_hit(invaders) -> None:
    app, keys = playing(invaders)
    shields = app.resource(Shields)
    before = shields.grids.copy()
    # shield 0 is 22 x 16 pixels centred on (40, 52): columns 29..50, rows 44..59 of the frame
    box = (29, 44, 51, 60)
    app.update()
    green = green_pixels(app, *box)
    assert green == int(before[0].sum())  # the frame shows the shield's grid
    cannon = entities(app, Cannon)[0]
    place(app, cannon, 36)  # the shot's pixel is at x 35: column 35 - 29 = 6 of the shield
    lost, first_dent = [], None
    for _ in range(12):
        keys.tap("space")
        run_until(app, lambda: entities(app, Shot), 5)
        run_until(app, lambda: not entities(app, Shot), 120)
        app.update()
        grid = shields.grids[0]
        lost.append(int(before[0].sum() - grid.sum()))
        if first_dent is None:
            first_dent = before[0] & ~grid
        if not grid[:, 6].any():
            break
    assert not shields.grids[0][:, 6].any(), "twelve shots bore through the shield"
    assert np.array_equal(shields.grids[1:], before[1:])  # the other shields are untouched
    steps = np.diff([0, *lost])
    assert np.all((steps > 0) & (steps <= 12)), lost  # each shot took a small dent
    assert lost[-1] < before[0].sum() // 3  # the shield is still mostly there
    removed = before[0] & ~shields.grids[0]
    columns = np.flatnonzero(removed.any(axis=0))
    assert columns.min() >= 6 - 2 and columns.max() <= 6 + 2, columns  # around the column hit
    assert green_pixels(app, *box) == int(shields.grids[0].sum())  # drawn as it is now
    # the first shot dented the shield at the lowest inked pixel above the cannon, no higher
    hit = lowest_ink(before[0], 6)
    assert first_dent[hit, 6] and not first_dent[: hit - 3].any(), np.argwhere(first_dent)
    # the dent is the shot's 4-row, 3-column diamond, centred on that pixel (row - 2 .. + 1)
    diamond = np.array([[0, 1, 0], [1, 1, 1], [1, 1, 1], [0, 1, 0]], bool)
    expected = np.zeros_like(before[0])
    expected[hit - 2:hit + 2, 5:8] = diamond
    assert np.array_equal(first_dent, expected & before[0]), np.argwhere(first_dent)


def test_bombs_erode_a_shield_from_above(invaders) -> None:
    app, _ = playing(invaders)
    disarm(app)
    shields = app.resource(Shields)
    before = shields.grids.copy()
    # a spike bomb over shield 1 (centred at x 85: columns 74..95), at column 90 - 74 - 1 = 15
    bomb = spawn_body(app, Bomb("spike"), "spike0", (90, 90), (0, -1.5), BOMB)
    run_until(app, lambda: bomb not in entities(app, Bomb), 60)
    removed = before[1] & ~shields.grids[1]
    rows, columns = np.nonzero(removed)
    assert 0 < len(rows) <= 25
    top_ink = int(np.flatnonzero(before[1][:, 15])[0])
    assert rows.min() <= top_ink + 1 and rows.max() <= top_ink + 3, (rows, top_ink)
    assert abs(columns.mean() - 15) <= 1.5
    assert np.array_equal(np.delete(shields.grids, 1, axis=0), np.delete(before, 1, axis=0))


def test_each_wave_starts_lower_down_to_a_floor(invaders) -> None:
    app, _ = playing(invaders)
    game = app.resource(Game)
    tops = []
    for wave in range(9):
        assert game.wave == wave
        tops.append(float(fleet(app)[:, 1].max()))
        assert len(aliens(app)) == 55 and len(entities(app, Shield)) == 4
        for alien in aliens(app):
            app.despawn(alien)
        run_until(app, lambda w=wave: game.wave == w + 1 and aliens(app), 200)
    drops = np.diff(tops)
    assert list(drops[:6]) == [-8.0] * 6 and list(drops[6:]) == [0.0] * 2, tops
    assert tops[0] == 184.0


def test_screens_title_play_game_over_and_again(invaders) -> None:
    keys = Keys()
    app = invaders(keys)
    app.update()
    assert app.state(Screen) is Screen.TITLE
    assert "PRESS SPACE TO PLAY" in texts(app) and not aliens(app)
    start_game(app, keys)
    assert "PRESS SPACE TO PLAY" not in texts(app)  # the title's entities left with it
    game = app.resource(Game)
    assert (game.lives, game.score, len(entities(app, Shield))) == (3, 0, 4)
    for lives in (2, 1, 0):  # a bomb dropped onto the cannon, three times
        run_until(app, lambda: entities(app, Cannon), 200)
        x, y, _ = body(app, entities(app, Cannon)[0])
        spawn_body(app, Bomb("spike"), "spike0", (x, y + 8), (0, -1.5), BOMB)
        run_until(app, lambda: not entities(app, Cannon), 10)
        assert game.lives == lives
    run_until(app, lambda: app.state(Screen) is Screen.GAME_OVER, 200)
    app.update()
    assert "GAME OVER" in texts(app) and not aliens(app)
    assert not entities(app, Shield)  # the wave's entities are gone
    keys.tap("space")  # too soon: the game over screen is shown for a moment first
    for _ in range(5):
        app.update()
    assert app.state(Screen) is Screen.GAME_OVER
    run_until(app, lambda: game.steps > 60, 100)
    keys.tap("space")
    run_until(app, lambda: app.state(Screen) is Screen.PLAYING, 5)
    app.update()
    assert (game.lives, game.score, game.wave, len(aliens(app))) == (3, 0, 0, 55)
    assert "GAME OVER" not in texts(app)


def test_game_over_returns_to_the_title_when_idle(invaders) -> None:
    app, _ = playing(invaders)
    app.resource(Game).lives = 1
    x, y, _ = body(app, entities(app, Cannon)[0])
    spawn_body(app, Bomb("spike"), "spike0", (x, y + 8), (0, -1.5), BOMB)
    run_until(app, lambda: app.state(Screen) is Screen.GAME_OVER, 200)
    frames = run_until(app, lambda: app.state(Screen) is Screen.TITLE, 1000)
    assert 880 <= frames <= 920  # about 15 seconds
    app.update()
    assert "PRESS SPACE TO PLAY" in texts(app)


def test_invasion_ends_the_game(invaders) -> None:
    app, _ = playing(invaders)
    for alien in aliens(app):  # the fleet's bottom row at y 30: the cannon's row
        transform = app.get(alien, Transform)
        transform.position = transform.position - (0, 90, 0)
    run_until(app, lambda: not entities(app, Cannon), 60)
    assert app.resource(Game).lives == 0
    run_until(app, lambda: app.state(Screen) is Screen.GAME_OVER, 200)


def test_the_art_is_bit_rows_of_the_project() -> None:
    assert art.bits(("#.", ".#")).tolist() == [[True, False], [False, True]]
    with pytest.raises(ValueError, match="one length"):
        art.bits(("#.", "#"), "bad")
    sheet = art.sheet_pixels()
    assert sheet.shape == (24, 128, 4)
    for name, rows in art.ART.items():
        index = art.FRAMES[name]
        cell = sheet[index // 8 * 8:(index // 8 + 1) * 8, index % 8 * 16:(index % 8 + 1) * 16]
        assert int((cell[..., 3] == 255).sum()) == sum(row.count("#") for row in rows), name


def test_keys_rebound_in_the_users_file(invaders, hiscore) -> None:
    config = hiscore.parent.parent / "config" / "sinewy-invaders"
    config.mkdir(parents=True)
    (config / "keys.toml").write_text('[actions]\nfire = ["enter", "up"]\n')
    keys = Keys()
    app = invaders(keys)
    app.update()
    assert "PRESS ENTER TO PLAY" in texts(app)
    keys.tap("space")  # no longer bound
    for _ in range(4):
        app.update()
    assert app.state(Screen) is Screen.TITLE
    keys.tap("up")
    run_until(app, lambda: app.state(Screen) is Screen.PLAYING, 5)
    run_until(app, lambda: entities(app, Cannon), 5)
    cannon = entities(app, Cannon)[0]
    place(app, cannon, 100)
    keys.hold("a")  # left is still bound to a and the left arrow
    for _ in range(60):
        app.update()
    assert body(app, cannon)[0] == 100 - 60  # a unit a step


def test_a_gamepad_plays(invaders) -> None:
    """The left stick or the d-pad moves the cannon, A starts the game and fires."""
    keys = Keys()
    app = invaders(keys)
    app.update()
    keys.queue += [[PadConnect(0, "pad")], [Press("pad0_a")], [Release("pad0_a")]]
    run_until(app, lambda: app.state(Screen) is Screen.PLAYING, 10)
    run_until(app, lambda: entities(app, Cannon), 5)
    cannon = entities(app, Cannon)[0]
    place(app, cannon, 100)
    keys.queue.append([PadAxes(0, (-0.3, 0.0, 0.0, 0.0, -1.0, -1.0))])  # short of the threshold
    for _ in range(10):
        app.update()
    assert body(app, cannon)[0] == 100
    keys.queue.append([PadAxes(0, (-0.9, 0.2, 0.0, 0.0, -1.0, -1.0))])
    for _ in range(30):
        app.update()
    assert body(app, cannon)[0] == 100 - 30  # a unit a step
    keys.queue += [[PadAxes(0, (0.0, 0.0, 0.0, 0.0, -1.0, -1.0)), Press("pad0_dpad_right")]]
    for _ in range(20):
        app.update()
    assert body(app, cannon)[0] == 100 - 30 + 20
    shots = app.resource(Game).shots_fired
    keys.queue += [[Press("pad0_a")], [Release("pad0_a")]]
    for _ in range(3):
        app.update()
    assert app.resource(Game).shots_fired == shots + 1


ARCADE_POINTS = {0: 30, 1: 20, 2: 10}  # per alien kind, top row (jelly) first, as in 1978
SAUCER_SCORES = {50, 100, 150, 300}


def shoot_down(app, keys, target: int) -> int:
    """Clear the column below ``target`` and the shields, fire from under it, and return the
    points the hit scored."""
    import esper
    from invaders.world import Alien

    x, y = (float(v) for v in body(app, target)[:2])
    for entity in aliens(app):
        position = body(app, entity)
        if abs(position[0] - x) < 1 and position[1] < y:
            app.despawn(entity)
    app.resource(Shields).grids[:] = False
    place(app, entities(app, Cannon)[0], x)
    game = app.resource(Game)
    before = game.score
    keys.tap("space")
    run_until(app, lambda: game.score != before, 200)
    with app.use_world():
        assert not esper.entity_exists(target) or not esper.has_component(target, Alien)
    return game.score - before


def test_each_alien_kind_scores_its_points(invaders) -> None:
    import esper
    from invaders.world import Alien

    app, keys = playing(invaders)
    for bomb in entities(app, Bomb):
        app.despawn(bomb)
    fleet_now = {entity: body(app, entity).copy() for entity in aliens(app)}
    middle = float(np.median(np.unique([p[0] for p in fleet_now.values()])))
    column = [e for e, p in fleet_now.items() if abs(p[0] - middle) < 1]
    with app.use_world():
        kinds = {e: esper.component_for_entity(e, Alien).kind for e in column}
    lowest_first = sorted(column, key=lambda e: fleet_now[e][1])
    for kind in (2, 1, 0):  # the lowest alien of each kind in the column, bottom up
        target = next(e for e in lowest_first if kinds[e] == kind and e in set(aliens(app)))
        assert shoot_down(app, keys, target) == ARCADE_POINTS[kind], kind


def test_one_extra_life_at_1500_points_once() -> None:
    game = Game()
    game.new_game()
    lives = game.lives
    game.add_points(1490)
    assert game.lives == lives
    game.add_points(10)  # 1500: the extra life
    assert game.lives == lives + 1
    game.add_points(1500)
    game.add_points(10_000)
    assert game.lives == lives + 1 and game.score == 13_000
    game.new_game()  # a new game may earn it again
    game.add_points(2000)
    assert game.lives == lives + 1


def test_the_saucer_scores_one_of_its_four_values(invaders) -> None:
    import esper
    from invaders.world import Saucer

    app, keys = playing(invaders)
    game = app.resource(Game)
    run_until(app, lambda: game.active, 120)
    game.saucer_timer = 1  # a saucer now
    run_until(app, lambda: entities(app, Saucer), 5)
    [saucer] = entities(app, Saucer)
    with app.use_world():
        worth = esper.component_for_entity(saucer, Saucer).points
    assert worth in SAUCER_SCORES
    app.resource(Shields).grids[:] = False
    for bomb in entities(app, Bomb):
        app.despawn(bomb)
    thin_out(app, 1)  # the shots fly up through the fleet: one alien is left in the way
    before = game.score
    for _ in range(300):  # shoot where the saucer will be when the shot gets there
        if not entities(app, Saucer):
            break
        if not entities(app, Shot):
            x, y = body(app, saucer)[:2]
            lead = x + float(app.get(saucer, Body).velocity[0]) * (y - 34) / 4.0
            if 12 < lead < 212:
                place(app, entities(app, Cannon)[0], lead)
                keys.tap("space")
        app.update()
    assert not entities(app, Saucer)
    assert game.score - before - worth in {0, *ARCADE_POINTS.values()}  # (the last alien too)
