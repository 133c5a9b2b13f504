"""SIGTERM and SIGINT stop ``sinewy run`` at a frame boundary: the recording is written whole
and the run says how it ended (exit status 128 + the signal, as a shell reports it)."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
SINEWY = Path(sys.executable).parent / "sinewy"
pytestmark = pytest.mark.gl


def _default_sigint() -> None:
    # make test may run as a background job, whose children inherit SIGINT ignored
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize("number", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_stops_the_run_and_keeps_the_recording(tmp_path: Path, number: int) -> None:
    target = tmp_path / "orbit.gif"
    run = subprocess.Popen([str(SINEWY), "run", str(ROOT / "examples" / "orbit.py"),
                            "--headless", "--size", "64x48", "--frames", "1000000",
                            "--record", str(target)], cwd=tmp_path, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True, preexec_fn=_default_sigint)
    try:
        deadline = time.monotonic() + 120
        while not list(tmp_path.glob(".orbit.gif.*.tmp")):  # the first frame is being written
            assert run.poll() is None, run.communicate()
            assert time.monotonic() < deadline, "the run never started recording"
            time.sleep(0.05)
        time.sleep(0.5)
        run.send_signal(number)
        out, err = run.communicate(timeout=120)
    finally:
        run.kill()
    assert run.returncode == 128 + number, (out, err)
    assert f"stopped by {signal.Signals(number).name}" in err and "Traceback" not in err, err
    with Image.open(target) as gif:
        assert gif.n_frames >= 2 and gif.size == (64, 48)
    assert not list(tmp_path.glob(".orbit.gif.*"))


def test_an_ignored_sigint_stays_ignored() -> None:
    """A background job's App leaves SIGINT ignored (stop it with SIGTERM), and a handler the
    caller had is given back when the run ends."""
    from sinewy.core.app import App

    seen = []
    previous = signal.signal(signal.SIGTERM, lambda *_: seen.append("caller"))
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        app = App(headless=True)
        app.add_system(lambda app: (signal.raise_signal(signal.SIGINT),
                                    app.time.frame == 3 and signal.raise_signal(signal.SIGTERM)))
        app.run(frames=50)
        assert app.time.frame == 4 and app.stop_signal == signal.SIGTERM  # SIGINT did nothing
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
        signal.raise_signal(signal.SIGTERM)
        assert seen == ["caller"]
    finally:
        signal.signal(signal.SIGTERM, previous)
        signal.signal(signal.SIGINT, signal.default_int_handler)


MEASURED = """
import resource, subprocess, sys
done = subprocess.run(sys.argv[1:], capture_output=True, text=True)
print(done.returncode, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
print(done.stdout[-400:], done.stderr[-400:], file=sys.stderr)
"""


@pytest.mark.timeout(1200)
def test_two_minutes_of_window_recording_stay_under_300_mb(tmp_path: Path, display) -> None:
    """Invaders in a window for 7200 frames (2 minutes at 60 steps a second), recorded to a GIF:
    the peak resident memory of the run, measured by the process that started it (its only
    child), stays under 300 MB. A recorder that kept its frames (every third, for 20 fps) would
    pass 300 MB within the first 1000 frames: each kept 640x480 RGB frame is 0.92 MB."""
    target = tmp_path / "long.gif"
    done = subprocess.run([sys.executable, "-c", MEASURED, str(SINEWY), "run",
                           str(ROOT / "games" / "invaders"), "--frames", "7200", "--record",
                           str(target)], cwd=tmp_path, capture_output=True, text=True)
    status, peak_kb = (int(v) for v in done.stdout.split())
    assert status == 0, done.stderr
    assert peak_kb < 300 * 1024, f"peak resident memory {peak_kb / 1024:.0f} MB"
    with Image.open(target) as gif:
        assert gif.n_frames > 100
