"""Input files: JSON lines with a versioned header, validated on read, written atomically."""

import json
import os
import re

import pytest
from sinewy.input.events import CursorMove, Press, Release, Scroll, Text
from sinewy.input.recording import InputFileError, InputLog, read_input_file, write_input_file

EVENTS = [
    (0, CursorMove(0.1, 1 / 3)),
    (0, Press("space")),
    (2, Release("space")),
    (2, Scroll(-0.5, 2.0)),
    (5, Text("hé")),
    (5, Press("mouse_left")),
]


def test_round_trip_is_exact_and_deterministic(tmp_path):
    path = tmp_path / "session.jsonl"
    log = InputLog(EVENTS, frames=6, fixed_dt=1 / 60)
    write_input_file(path, log)
    first = path.read_bytes()
    assert read_input_file(path) == log
    write_input_file(path, read_input_file(path))
    assert path.read_bytes() == first
    header = json.loads(first.splitlines()[0])
    assert header == {"format": "sinewy-input", "version": 2, "frames": 6, "fixed_dt": 1 / 60}
    assert json.loads(first.splitlines()[2]) == {"frame": 0, "press": "space"}


def test_hand_written_script_is_sorted_stably_and_names_normalised(tmp_path):
    path = tmp_path / "script.jsonl"
    path.write_text(
        '{"format": "sinewy-input", "version": 1}\n\n'
        '{"frame": 4, "release": "Esc"}\n'
        '{"frame": 1, "press": "esc"}\n'
        '{"frame": 4, "press": "a"}\n'
    )
    log = read_input_file(path)
    assert log.events == [(1, Press("escape")), (4, Release("escape")), (4, Press("a"))]
    assert log.frames is None and log.fixed_dt is None


HEADER = '{"format": "sinewy-input", "version": 1}\n'


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", r"empty; expected a header line"),
        ('{"frame": 0, "press": "a"}\n', r":1: expected the header"),
        ('{"format": "sinewy-input", "version": 3}\n', r":1: format version 3 not supported "
         r"\(expected 1 or 2\)"),
        ('{"format": "sinewy-input", "version": 1, "frames": -1}\n', r"'frames' must be"),
        ('{"format": "sinewy-input", "version": 1, "fixed_dt": 0}\n', r"'fixed_dt' must be"),
        (HEADER + '{"frame": 0, "press": "spcae"}\n', r":2: field 'press': unknown key"),
        (HEADER + '{"frame": -1, "press": "a"}\n', r":2: field 'frame' must be an integer"),
        (HEADER + '{"frame": true, "press": "a"}\n', r":2: field 'frame' must be an integer"),
        (HEADER + '{"frame": 0, "press": "a", "release": "a"}\n', r":2: expected 'frame' and"),
        (HEADER + '{"frame": 0, "jump": "a"}\n', r":2: expected 'frame' and exactly one of"),
        (HEADER + '{"frame": 0, "cursor": [1, "2"]}\n', r":2: field 'cursor' must be \[x, y\]"),
        (HEADER + '{"frame": 0, "scroll": [1, NaN]}\n', r":2: field 'scroll' must be \[x, y\]"),
        (HEADER + '{"frame": 0, "text": ""}\n', r":2: field 'text' must be a non-empty"),
        (HEADER + "[1, 2]\n", r":2: expected a JSON object, got list"),
        (HEADER + '\n{"frame": 0, "press": \n', r":3: not valid JSON"),
        (HEADER + '{"frame": 0, "dt": -0.01}\n', r":2: field 'dt' must be a number of seconds"),
        (HEADER + '{"frame": 0, "dt": 0.01, "press": "a"}\n', r":2: a clock line is"),
        (HEADER + '{"frame": 1, "dt": 0.1}\n{"frame": 1, "dt": 0.2}\n',
         r":3: a second clock line for frame 1"),
        ('{"format": "sinewy-input", "version": 1, "frames": 2}\n{"frame": 2, "press": "a"}\n',
         r":2: line for frame 2 but the header says the session ran 2 frames"),
        (HEADER + '{"frame": 0, "dt": 1e308}\n',  # overflowed the audio sink's clock
         r":2: field 'dt' must be a number of seconds from 0 to 86400, got 1e\+308"),
        (HEADER + '{"frame": 0, "dt": 86400.5}\n', r":2: field 'dt' must be a number of sec"),
        (HEADER + '{"frame": 2000000, "dt": 0.01}\n', r":2: field 'frame' must be below 2000000"),
        ('{"format": "sinewy-input", "version": 1, "frames": 1000000000000000}\n',
         r":1: header field 'frames' must be an integer from 0 to 2000000, got 1000000000000000"),
        ('{"format": "sinewy-input", "version": 1, "fixed_dt": 1e300}\n',
         r":1: header field 'fixed_dt' must be a number of seconds > 0 and at most 86400"),
    ],
)
def test_bad_files_name_the_file_line_and_field(tmp_path, text, message):
    path = tmp_path / "bad.jsonl"
    path.write_text(text)
    with pytest.raises(InputFileError, match=r"bad\.jsonl.*" + message):
        read_input_file(path)


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(InputFileError, match=r"nope\.jsonl: cannot read input file"):
        read_input_file(tmp_path / "nope.jsonl")
    binary = tmp_path / "bin.jsonl"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(InputFileError, match=r"bin\.jsonl:1: not UTF-8 text \(byte 1 of"):
        read_input_file(binary)


def test_failed_write_keeps_the_old_file_and_leaves_no_temp(tmp_path, monkeypatch):
    path = tmp_path / "session.jsonl"
    write_input_file(path, InputLog(EVENTS[:2], frames=1))
    before = path.read_bytes()

    def broken_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk full"):
        write_input_file(path, InputLog(EVENTS, frames=6))
    assert path.read_bytes() == before
    assert os.listdir(tmp_path) == ["session.jsonl"]


def test_clock_lines_round_trip_before_the_events_of_their_frame(tmp_path):
    path = tmp_path / "clock.jsonl"
    log = InputLog(EVENTS, frames=6, fixed_dt=0.02, frame_dts=[(0, 0.02), (2, 0.0), (3, 0.035)])
    write_input_file(path, log)
    lines = [json.loads(line) for line in path.read_text().splitlines()]
    assert lines[1] == {"frame": 0, "dt": 0.02}
    assert lines[4] == {"frame": 2, "dt": 0.0} and lines[5]["frame"] == 2
    assert read_input_file(path) == log


LONG = ":2: line longer than 65536 bytes$"
HOSTILE = {  # a file's text -> the error, which names the file and line, briefly
    "100k-deep JSON": (HEADER + "[" * 100_000 + "]" * 100_000 + "\n", LONG),
    "30k-deep JSON": (HEADER + '{"frame": 0, "press": "a"}\n' + "[" * 30_000 + "]" * 30_000
                      + "\n", r":3: JSON nested too deeply$"),
    "5000-digit integer": (HEADER + '{"frame": ' + "9" * 5000 + ', "press": "a"}\n',
                           r":2: integer '9{10,20}\.\.\.9+' has more than 18 digits$"),
    "5000-digit frames": ('{"format": "sinewy-input", "version": 1, "frames": ' + "1" * 5000
                          + "}\n", r":1: integer .* has more than 18 digits$"),
    "2 MB unknown key": (HEADER + '{"frame": 0, "' + "k" * 2_000_000 + '": 1}\n', LONG),
    "60 KB unknown key": (HEADER + '{"frame": 0, "' + "k" * 60_000 + '": 1}\n',
                          r":2: expected 'frame' and exactly one of .*; "
                          r"got keys \['frame', 'k+\.\.\.k+'\]$"),
    "60 KB control name": (HEADER + '{"frame": 0, "press": "' + "z" * 60_000 + '"}\n',
                           r":2: field 'press': unknown key or button 'z+\.\.\.z+' \(keys"),
    "60 KB clock line": (HEADER + '{"frame": 0, "dt": 0.1, "x": "' + "y" * 60_000 + '"}\n',
                         r":2: a clock line is .*, got \{.*\.\.\..*\}$"),
    "60 KB cursor": (HEADER + '{"frame": 0, "cursor": [' + "1," * 30_000 + "1]}\n",
                     r":2: field 'cursor' must be \[x, y\] finite numbers, "
                     r"got \[1, 1, .*\.\.\.\]$"),
    "bad UTF-8 on line 3": (HEADER + '{"frame": 0, "text": "ok"}\n{"frame": 1, "text": "\xff"}\n',
                            r":3: not UTF-8 text \(byte 23 of the line\)$"),
}


@pytest.mark.parametrize("name", list(HOSTILE))
def test_hostile_files_name_file_and_line_briefly(tmp_path, name):
    text, message = HOSTILE[name]
    path = tmp_path / "bad.jsonl"
    path.write_bytes(text.encode("utf-8", "surrogateescape") if "\xff" not in text else
                     text.encode("latin-1"))
    with pytest.raises(InputFileError) as error:
        read_input_file(path)
    assert str(error.value).startswith(f"{path}:"), str(error.value)[:300]
    assert re.search(message, str(error.value)), str(error.value)[:300]
    assert len(str(error.value)) < 400 + len(str(path))


def test_the_event_count_is_bounded(tmp_path, monkeypatch):
    import sinewy.input.recording as recording

    monkeypatch.setattr(recording, "MAX_EVENTS", 3)
    path = tmp_path / "long.jsonl"
    path.write_text(HEADER + "".join(f'{{"frame": {i}, "press": "a"}}\n' for i in range(3)))
    assert len(read_input_file(path).events) == 3
    path.write_text(HEADER + "\n" + "".join(f'{{"frame": {i}, "press": "a"}}\n' for i in range(4)))
    with pytest.raises(InputFileError, match=r"long\.jsonl:6: more than 3 events and clock lines"):
        read_input_file(path)


def test_a_long_recording_reads_in_memory_proportional_to_its_events(tmp_path):
    """Streaming: reading 200k events peaks at the events kept (about 200 bytes each), not at
    the file's text, its lines and their parsed objects all at once."""
    import tracemalloc

    events = [(i, CursorMove(i * 0.5, i * 0.25)) if i % 2 else (i, Press("space"))
              for i in range(200_000)]
    path = tmp_path / "long.jsonl"
    write_input_file(path, InputLog(events, frames=200_000, fixed_dt=1 / 60))
    tracemalloc.start()
    try:
        log = read_input_file(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert log.events == events
    assert peak < 300 * len(events), f"{peak / len(events):.0f} bytes per event"
