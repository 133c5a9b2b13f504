"""sinewy gears replays exactly: the committed recording of its computer player (300 frames)
gives the same score and the same frames (hashed one by one) on every run, each run a fresh
process as a player's is, and a new recording of the computer player replays to its own
frames."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.gl
HERE = Path(__file__).parent
SESSION = HERE / "data" / "gears-session.jsonl"  # the computer player, 300 frames
# what the committed session plays to: a change to a rule, the level or the renderer shows
# here (then look at a recording of it, and pin the new values only if the change is meant)
SESSION_SCORE = 20
SESSION_DIGEST = "1bace77692e04d71d1beb4f59e91eebbc611d0e3e796757ccd3feb6cc242273e"


@pytest.fixture(scope="module")
def environment(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """The runs' environment: a cache with the robot converted once, no user keys."""
    from sinewy.gltf.convert import convert_file

    cache = tmp_path_factory.mktemp("cache")
    (cache / "sinewy" / "gears").mkdir(parents=True)
    convert_file(HERE.parents[1] / "games" / "gears" / "assets" / "RobotExpressive.glb",
                 cache / "sinewy" / "gears" / "RobotExpressive.snw")
    env = {k: v for k, v in os.environ.items() if k != "GEARS_ENEMIES"}
    return {**env, "XDG_CACHE_HOME": str(cache),
            "XDG_CONFIG_HOME": str(tmp_path_factory.mktemp("config"))}


def run(environment: dict[str, str], *args: str) -> dict:
    done = subprocess.run([sys.executable, str(HERE / "gears_hashes.py"), *args],
                          capture_output=True, text=True, timeout=900, env=environment)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_the_recorded_session_replays_to_the_same_frames_every_run(headless, environment
                                                                   ) -> None:
    first = run(environment, str(SESSION))
    second = run(environment, str(SESSION))
    hashes = first["hashes"]
    assert len(hashes) == 300  # the replay ran the recorded frames, then stopped
    assert first["score"] > 0  # a game was played: the title left, gears collected
    assert len(set(hashes)) > 200  # the frames change (nearly) every frame
    assert first == second
    digest = hashlib.sha256("".join(hashes).encode()).hexdigest()
    assert (first["score"], digest) == (SESSION_SCORE, SESSION_DIGEST), (first["score"],
                                                                          digest)


def test_a_recording_of_the_computer_player_replays_exactly(headless, environment,
                                                            tmp_path: Path) -> None:
    recording = tmp_path / "session.jsonl"
    played = run(environment, "--record", str(recording), "150")
    replayed = run(environment, str(recording))
    assert len(played["hashes"]) == 150 and played == replayed
