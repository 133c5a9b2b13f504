"""Property tests: random event streams keep the state's edge rules and replay exactly."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st
from sinewy.input.events import CursorMove, Press, Release, Scroll, Text
from sinewy.input.recording import InputLog, read_input_file, write_input_file
from sinewy.input.sources import ScriptedSource
from sinewy.input.state import InputState

CONTROLS = ["a", "space", "mouse_left"]
finite = st.floats(-1e6, 1e6, allow_nan=False)
event = st.one_of(
    st.builds(Press, st.sampled_from(CONTROLS)),
    st.builds(Release, st.sampled_from(CONTROLS)),
    st.builds(CursorMove, finite, finite),
    st.builds(Scroll, finite, finite),
    st.builds(Text, st.text(min_size=1, max_size=3)),
)
frames = st.lists(st.lists(event, max_size=5), min_size=1, max_size=12)


@settings(max_examples=100, deadline=None)
@given(frames)
def test_edges_follow_the_last_event_of_each_control(per_frame):
    state = InputState()
    for events in per_frame:
        state.begin_frame()
        for e in events:
            state.apply(e)
        for control in CONTROLS:
            mine = [e for e in events if isinstance(e, Press | Release) and e.control == control]
            before = state.held_before(control)
            expected_held = isinstance(mine[-1], Press) if mine else before
            assert state.held(control) == expected_held
            if not mine:
                assert not state.pressed(control) and not state.released(control)
            if state.pressed(control):
                assert any(isinstance(e, Press) for e in mine)
                assert state.held(control) or state.released(control)
            if state.released(control):
                assert before or state.pressed(control)
            if before != state.held(control):
                assert state.pressed(control) if state.held(control) else state.released(control)


@settings(max_examples=25, deadline=None)
@given(frames)
def test_any_session_round_trips_through_a_file_frame_for_frame(tmp_path_factory, per_frame):
    timed = [(n, e) for n, events in enumerate(per_frame) for e in events]
    path = tmp_path_factory.mktemp("prop") / "session.jsonl"
    write_input_file(path, InputLog(timed, frames=len(per_frame), fixed_dt=1 / 60))

    def play(source: ScriptedSource) -> list[tuple]:
        state = InputState()
        snapshots = []
        for _ in per_frame:
            state.begin_frame()
            for e in source.poll(state.frame):
                state.apply(e)
            snapshots.append(state.snapshot())
        return snapshots

    assert play(ScriptedSource.from_file(path)) == play(ScriptedSource(timed))
    assert read_input_file(path).events == timed
