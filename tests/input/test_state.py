"""InputState: edge-triggered pressed/released valid for exactly one frame, held level, mouse."""

import pytest
from sinewy.input.events import CursorMove, Press, Release, Scroll, Text
from sinewy.input.keys import UnknownControlError
from sinewy.input.state import InputState


def frame(state, *events):
    state.begin_frame()
    for event in events:
        state.apply(event)
    return state.pressed("space"), state.held("space"), state.released("space")


def test_press_hold_release_edges_last_one_frame():
    state = InputState()
    assert frame(state) == (False, False, False)
    assert frame(state, Press("space")) == (True, True, False)
    assert frame(state) == (False, True, False)
    assert frame(state) == (False, True, False)
    assert frame(state, Release("space")) == (False, False, True)
    assert frame(state) == (False, False, False)
    assert state.frame == 5


def test_tap_within_one_frame_gives_both_edges():
    state = InputState()
    assert frame(state, Press("space"), Release("space")) == (True, False, True)
    assert frame(state) == (False, False, False)


def test_release_then_press_within_one_frame_keeps_it_held():
    state = InputState()
    frame(state, Press("space"))
    assert frame(state, Release("space"), Press("space")) == (True, True, True)
    assert state.held_before("space")


def test_repeated_press_and_stray_release_give_no_edge():
    state = InputState()
    frame(state, Press("space"))
    assert frame(state, Press("space")) == (False, True, False)
    frame(state, Release("space"))
    assert frame(state, Release("space")) == (False, False, False)


def test_keys_are_independent_and_buttons_share_the_name_space():
    state = InputState()
    state.begin_frame()
    state.apply(Press("a"))
    state.apply(Press("mouse_left"))
    assert state.pressed("a") and state.pressed("mouse_left") and not state.pressed("b")
    assert state.held_controls == state.pressed_controls == {"a", "mouse_left"}
    state.begin_frame()
    state.apply(Release("mouse_left"))
    assert state.held("a") and state.released("mouse_left") and not state.released("a")
    assert state.pressed_controls == set() and state.released_controls == {"mouse_left"}


def test_queries_accept_aliases_and_reject_unknown_names():
    state = InputState()
    state.begin_frame()
    state.apply(Press("escape"))
    assert state.pressed("Esc")
    with pytest.raises(UnknownControlError, match="'spcae'"):
        state.held("spcae")


def test_cursor_delta_scroll_and_text_are_per_frame():
    state = InputState()
    state.begin_frame()
    state.apply(CursorMove(10.0, 20.0))
    state.apply(CursorMove(15.0, 22.0))
    state.apply(Scroll(0.0, 1.0))
    state.apply(Scroll(0.5, 2.0))
    state.apply(Text("h"))
    state.apply(Text("i"))
    assert state.cursor == (15.0, 22.0)
    assert state.cursor_delta == (15.0, 22.0)
    assert state.scroll == (0.5, 3.0)
    assert state.text == "hi"
    state.begin_frame()
    assert state.cursor == (15.0, 22.0)
    assert state.cursor_delta == (0.0, 0.0)
    assert state.scroll == (0.0, 0.0)
    assert state.text == ""
    state.apply(CursorMove(14.0, 30.0))
    assert state.cursor_delta == (-1.0, 8.0)


def test_apply_rejects_non_events():
    state = InputState()
    with pytest.raises(TypeError, match="not an input event"):
        state.apply("space")


def test_events_check_and_normalise_control_names():
    assert Press("Return") == Press("enter")
    with pytest.raises(UnknownControlError, match="'spcae'"):
        Release("spcae")


def test_step_edges_reach_exactly_one_fixed_step():
    steps = [0]
    state = InputState(step_count=lambda: steps[0])
    seen = []

    def frame(fixed_steps, *events):
        state.begin_frame()
        for event in events:
            state.apply(event)
        for _ in range(fixed_steps):
            seen.append((state.step_pressed("space"), state.step_released("space"),
                         state.held("space")))
            steps[0] += 1

    frame(0, Press("space"))  # no step ran: the press waits
    frame(2)  # the first step sees it, the second does not
    frame(1, Release("space"))
    frame(0, Press("space"), Release("space"))  # a tap in a frame without a step
    frame(0)
    frame(1)
    frame(1)
    assert seen == [
        (True, False, True),
        (False, False, True),
        (False, True, False),
        (True, True, False),
        (False, False, False),
    ]


def test_without_a_step_count_step_edges_are_frame_edges():
    state = InputState()
    for events in ([Press("a")], [], [Release("a")], []):
        state.begin_frame()
        for event in events:
            state.apply(event)
        assert state.step_pressed("a") == state.pressed("a")
        assert state.step_released("a") == state.released("a")
