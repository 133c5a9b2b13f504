"""Replays are exact: the same recorded input file gives the same score and the same frames
(hashed one by one) on every run, and replaying a recorded session of the computer player
gives the session's own frames back."""

from __future__ import annotations

import hashlib
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from invaders.world import Game
from sinewy.render import Recorder

pytestmark = pytest.mark.gl
SESSION = Path(__file__).parent / "data" / "session.jsonl"  # the computer player, 600 frames
SINEWY = Path(sys.executable).with_name("sinewy")
# what the committed session plays to: a change to a rule, a sprite or the renderer shows here
# (then look at a recording of it, and pin the new values only if the change is meant)
SESSION_SCORE, SESSION_SHOTS = 220, 17
SESSION_DIGEST = "227c2ece507026f0d4899d3620b7bbb2d7cc46e17bdb847e79866d5af2956cde"
ROOT = Path(__file__).resolve().parents[2]


class FrameHashes(Recorder):
    """A recorder that keeps a SHA-256 of each rendered frame instead of the frame."""

    def __init__(self) -> None:
        super().__init__()
        self.hashes: list[str] = []

    def offer(self, frame_reader) -> None:
        self.hashes.append(hashlib.sha256(frame_reader().tobytes()).hexdigest())


def play(invaders, monkeypatch, tmp_path: Path, run: int, **input_options) -> tuple:
    """Run the game to its end (a replay ends itself; else ``frames``); returns the score,
    shots fired and the frame hashes. Each run starts from no hi-score file."""
    monkeypatch.setenv("INVADERS_HISCORE", str(tmp_path / f"hiscore-{run}.json"))
    frames = input_options.pop("frames", None)
    app = invaders(None, **input_options)
    hashes = FrameHashes()
    app.insert_resource(hashes, as_type=Recorder)
    app.run(frames=frames)
    game = app.resource(Game)
    return game.score, game.shots_fired, hashes.hashes


def test_the_recorded_session_replays_to_the_same_frames_every_run(invaders, monkeypatch,
                                                                   tmp_path: Path) -> None:
    first = play(invaders, monkeypatch, tmp_path, 1, replay=SESSION)
    second = play(invaders, monkeypatch, tmp_path, 2, replay=SESSION)
    score, shots, hashes = first
    assert len(hashes) == 600  # the replay ran the recorded frames, then stopped
    assert score > 0 and shots > 10  # a game was played: the title left, shots hit
    assert len(set(hashes)) > 300  # the frames change (nearly) every frame
    assert first == second
    digest = hashlib.sha256("".join(hashes).encode()).hexdigest()
    assert (score, shots, digest) == (SESSION_SCORE, SESSION_SHOTS, SESSION_DIGEST), (
        score, shots, digest)


def test_a_recording_of_the_computer_player_replays_exactly(invaders, monkeypatch,
                                                            tmp_path: Path) -> None:
    recording = tmp_path / "session.jsonl"
    played = play(invaders, monkeypatch, tmp_path, 1, record=recording, frames=300)
    replayed = play(invaders, monkeypatch, tmp_path, 2, replay=recording)
    assert played[0] > 0 and len(played[2]) == 300
    assert replayed == played


def score_line(*args: str, hiscore: Path) -> str:
    done = subprocess.run([str(SINEWY), "run", "games/invaders", "--headless", *args],
                          capture_output=True, text=True, timeout=300, cwd=ROOT,
                          env={**os.environ, "INVADERS_HISCORE": str(hiscore)})
    assert done.returncode == 0, done.stderr
    match = re.search(r"invaders: (score \d+, hi-score \d+, wave \d+, lives \d+, \d+ frames)",
                      done.stdout)
    assert match, done.stdout
    return match.group(1)


def test_sinewy_run_replays_the_session_to_the_same_score(headless, tmp_path: Path) -> None:
    lines = {score_line("--replay-input", str(SESSION), "--size", "224x256",
                        hiscore=tmp_path / f"hiscore-{run}.json") for run in range(2)}
    assert len(lines) == 1 and "600 frames" in lines.pop()
