"""Game states: OnEnter/OnExit at frame boundaries, run_if(in_state), DespawnOnExit, over many
frames with transitions back and forth, checked against a log written by plain code."""

from __future__ import annotations

import enum
from dataclasses import dataclass

import esper
import numpy as np
import pytest
from sinewy.core.app import App, DespawnOnExit, OnEnter, OnExit, Stage, in_state
from sinewy.core.states import StateError


class Screen(enum.Enum):
    TITLE = enum.auto()
    PLAYING = enum.auto()
    OVER = enum.auto()


class Paused(enum.Enum):
    NO = enum.auto()
    YES = enum.auto()


@dataclass
class Alien:
    n: int


def test_a_game_goes_title_playing_over_and_back_over_many_frames() -> None:
    """The script asks for a change in some frame's UPDATE; the change, its OnExit and OnEnter
    systems and the despawns happen when the next frame starts, before INPUT."""
    script = {3: Screen.PLAYING, 8: Screen.OVER, 10: Screen.TITLE, 12: Screen.PLAYING,
              15: Screen.PLAYING}  # frame 15: PLAYING again, so it leaves and re-enters it
    app = App(headless=True)
    app.init_state(Screen.TITLE)
    log: list[tuple[int, str]] = []
    aliens = app.table("aliens", {"x": ((), np.float32)})

    def note(what: str):
        return lambda app: log.append((app.time.frame, what))

    def spawn_wave(app: App) -> None:
        log.append((app.time.frame, "spawn"))
        for n in range(3):
            entity = app.spawn(Alien(n), DespawnOnExit(Screen.PLAYING))
            aliens.add(entity, x=n)
        app.spawn(Alien(99))  # untagged: survives every transition

    def march(app: App) -> None:
        aliens.x += 1

    def script_system(app: App) -> None:
        wanted = script.get(app.time.frame)
        if wanted is not None:
            app.set_state(wanted)

    for screen in Screen:
        app.add_system(note(f"enter {screen.name}"), OnEnter(screen))
        app.add_system(note(f"exit {screen.name}"), OnExit(screen))
    app.add_system(spawn_wave, OnEnter(Screen.PLAYING))
    app.add_system(note("input"), Stage.INPUT)
    app.add_system(script_system, Stage.UPDATE)
    app.add_system(march, Stage.UPDATE, run_if=in_state(Screen.PLAYING))
    seen: list[Screen] = []
    app.add_system(lambda app: seen.append(app.state(Screen)), Stage.RENDER)
    counts: list[tuple[int, int]] = []

    def count(app: App) -> None:
        with app.use_world():
            counts.append((len(esper.get_component(Alien)), len(aliens)))

    app.add_system(count, Stage.RENDER)
    app.run(frames=18)

    transitions = [entry for entry in log if entry[1] != "input"]
    assert transitions == [
        (0, "enter TITLE"),
        (4, "exit TITLE"), (4, "enter PLAYING"), (4, "spawn"),
        (9, "exit PLAYING"), (9, "enter OVER"),
        (11, "exit OVER"), (11, "enter TITLE"),
        (13, "exit TITLE"), (13, "enter PLAYING"), (13, "spawn"),
        (16, "exit PLAYING"), (16, "enter PLAYING"), (16, "spawn"),
    ]
    # each transition runs before that frame's INPUT systems
    for frame in (0, 4, 9, 11, 13, 16):
        assert log.index((frame, "input")) > max(
            i for i, entry in enumerate(log) if entry[0] == frame and entry[1] != "input"
        )
    # the state seen by RENDER systems: the change waits for the next frame
    expected = []
    state = Screen.TITLE
    for frame in range(18):
        expected.append(state)
        state = script.get(frame, state)
    assert seen == expected
    # tagged aliens live exactly while PLAYING; the untagged ones stay
    untagged = [0] * 18
    for frame in range(18):
        untagged[frame] = sum(1 for f in (4, 13, 16) if f <= frame)
    playing = [s is Screen.PLAYING for s in expected]
    assert counts == [
        (untagged[f] + (3 if playing[f] else 0), 3 if playing[f] else 0) for f in range(18)
    ]
    # march ran once per fixed step while PLAYING only: rows added at frame 16 marched twice
    np.testing.assert_array_equal(aliens.x, [2, 3, 4])


def test_conditions_are_checked_each_fixed_step_and_states_are_independent() -> None:
    app = App(headless=True)
    app.init_state(Screen.TITLE)
    app.init_state(Paused.NO)
    steps: list[tuple[int, Screen, Paused]] = []

    def step(app: App) -> None:
        steps.append((app.time.frame, app.state(Screen), app.state(Paused)))

    def both(app: App) -> bool:
        return in_state(Screen.PLAYING)(app) and in_state(Paused.NO)(app)

    app.add_system(step, Stage.UPDATE, run_if=both)
    order: list[str] = []
    app.add_system(lambda app: order.append("exit paused"), OnExit(Paused.NO))
    app.add_system(lambda app: order.append("exit title"), OnExit(Screen.TITLE))

    def drive(app: App) -> None:
        frame = app.time.frame
        if frame == 1:  # Paused changes first in this frame, but Screen was initialised first
            app.set_state(Paused.YES)
            app.set_state(Screen.PLAYING)
        if frame == 3:
            app.set_state(Paused.NO)
        if frame == 5:  # asked twice in one frame: the last one wins
            app.set_state(Screen.OVER)
            app.set_state(Screen.PLAYING)

    app.add_system(drive, Stage.INPUT)
    app.run(frames=8)
    assert [f for f, _, _ in steps] == [4, 5, 6, 7]
    assert order == ["exit title", "exit paused"]
    assert app.state(Screen) is Screen.PLAYING and app.state(Paused) is Paused.NO


def test_a_change_asked_for_in_a_transition_waits_for_the_next_frame() -> None:
    app = App(headless=True)
    app.init_state(Screen.TITLE)
    log: list[tuple[int, str]] = []
    app.add_system(lambda app: (log.append((app.time.frame, "title")),
                                app.set_state(Screen.PLAYING)), OnEnter(Screen.TITLE))
    app.add_system(lambda app: (log.append((app.time.frame, "playing")),
                                app.set_state(Screen.OVER)), OnEnter(Screen.PLAYING))
    app.add_system(lambda app: log.append((app.time.frame, "over")), OnEnter(Screen.OVER))
    app.run(frames=4)
    assert log == [(0, "title"), (1, "playing"), (2, "over")]


def test_states_are_checked() -> None:
    app = App(headless=True)
    with pytest.raises(StateError, match=r"no Screen state: call app.init_state\(Screen"):
        app.set_state(Screen.PLAYING)
    with pytest.raises(StateError, match="no Screen state"):
        app.state(Screen)
    app.init_state(Screen.TITLE)
    assert app.state(Screen) is Screen.TITLE  # before the first frame enters it
    with pytest.raises(ValueError, match="Screen is already a state"):
        app.init_state(Screen.OVER)
    with pytest.raises(TypeError, match="expected an Enum member, got 'TITLE'"):
        app.init_state("TITLE")
    with pytest.raises(TypeError, match="expected an Enum member"):
        in_state(3)
    with pytest.raises(TypeError, match="OnEnter takes an Enum member"):
        app.add_system(lambda app: None, OnEnter("PLAYING"))
    with pytest.raises(TypeError, match=r"run_if: .*cannot be called as f\(app\)"):
        app.add_system(lambda app: None, Stage.UPDATE, run_if=lambda: True)
    assert repr(in_state(Screen.OVER)) == "in_state(Screen.OVER)"
