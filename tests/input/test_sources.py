"""Scripted and recording sources behind the one InputSource interface."""

from sinewy.input.events import CursorMove, Press, Release
from sinewy.input.recording import read_input_file
from sinewy.input.sources import InputSource, RecordingSource, ScriptedSource


def test_scripted_source_delivers_each_event_at_its_frame_in_order():
    source = ScriptedSource([(2, Release("a")), (0, Press("a")), (2, CursorMove(1.0, 2.0))])
    assert isinstance(source, InputSource)
    assert source.poll(0) == [Press("a")]
    assert source.poll(1) == []
    assert not source.finished
    assert source.poll(2) == [Release("a"), CursorMove(1.0, 2.0)]
    assert source.finished and source.poll(3) == []


def test_scripted_source_delivers_skipped_frames_late_not_never():
    source = ScriptedSource([(1, Press("a")), (3, Release("a"))])
    assert source.poll(5) == [Press("a"), Release("a")]


def test_recording_source_writes_what_it_passed_on(tmp_path):
    path = tmp_path / "rec.jsonl"
    inner = ScriptedSource([(0, Press("w")), (3, Release("w"))])
    recorder = RecordingSource(inner, path, fixed_dt=0.02)
    delivered = [recorder.poll(frame) for frame in range(5)]
    assert not path.exists()
    recorder.close()
    recorder.close()
    log = read_input_file(path)
    assert log.frames == 5 and log.fixed_dt == 0.02
    assert log.events == [(0, Press("w")), (3, Release("w"))]
    replay = ScriptedSource.from_file(path)
    assert replay.frames == 5
    assert [replay.poll(frame) for frame in range(5)] == delivered


def test_an_action_source_holds_the_first_control_of_each_action_it_names():
    from sinewy.core.app import App
    from sinewy.input import Actions, ActionSource, InputPlugin

    plan = [["fire"], ["fire", "left"], ["left", "unbound"], []]

    class Player(ActionSource):
        def decide(self):
            return plan.pop(0)

    app = App([InputPlugin()], headless=True)
    app.build()
    actions = app.resource(Actions)
    actions.bind("fire", "space", "pad_a")
    actions.bind("left", "a")
    actions.bind("unbound")
    player = Player(app)
    got = [player.poll(frame) for frame in range(4)]
    assert got == [[Press("space")], [Press("a")], [Release("space")], [Release("a")]]
    assert player.held == set()
