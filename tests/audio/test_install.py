"""sinewy-audio installed alone (core and audio from their folders, into a fresh virtual
environment) is found through its entry point and mixes a sound headless."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

from fresh_venv import fresh_venv

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = '''
import importlib.util, json
import numpy as np
from sinewy.audio import Audio, NullSink, synth
from sinewy.core.app import App, Stage
from sinewy.core.discovery import discover

heard, voices = [], []
app = App(discover=True, headless=True)
app.build()
app.plugin("audio").sink = NullSink(lambda block: heard.append(block.copy()))
tone = synth.envelope(synth.tone(440.0, 0.05), release=0.01)

def start(app):
    audio = app.resource(Audio)
    voices.append(audio.play(audio.from_samples(tone), volume=0.5))

app.add_system(start, Stage.STARTUP)
app.run(frames=6)
mix = np.concatenate(heard)
expected = np.zeros_like(mix)
expected[:len(tone)] = 0.5 * tone[:, None]
print(json.dumps({
    "plugins": sorted(info.name for info in discover()),
    "frames": len(mix),
    "error": float(np.abs(mix - expected).max()),
    "state": voices[0].state.value,
    "render": importlib.util.find_spec("sinewy.render") is not None,
}))
'''


def test_the_distribution_alone_installs_and_mixes_headless(tmp_path: Path) -> None:
    python = fresh_venv(tmp_path / "venv", "core", "audio")
    ran = subprocess.run([str(python), "-c", SCRIPT], capture_output=True, text=True,
                         timeout=120, cwd=tmp_path)
    assert ran.returncode == 0, ran.stderr
    result = json.loads(ran.stdout)
    assert result == {"plugins": ["audio", "core"], "frames": 6 * 800, "error": 0.0,
                      "state": "finished", "render": False}
