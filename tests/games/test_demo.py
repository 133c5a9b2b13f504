"""``make demo`` installs what a user needs: its venv (the Makefile's own rule, run into a
temporary folder) has the engine's plugins and no dev group: no test tools, and no test-only
plugin adding options or commands to ``sinewy``."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_the_demo_venv_is_a_users(tmp_path: Path) -> None:
    if shutil.which("make") is None or not (ROOT / "build" / "tools" / "bin" / "uv").exists():
        pytest.skip("make or build/tools/bin/uv is missing (`make venv` installs uv)")
    demo = tmp_path / "demo"
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "MAKEFLAGS")}
    done = subprocess.run(["make", "-s", f"DEMO={demo}", f"{demo}/venv/.synced"], cwd=ROOT,
                          capture_output=True, text=True, timeout=600, env=env)
    assert done.returncode == 0, done.stderr[-3000:]
    sinewy = demo / "venv" / "bin" / "sinewy"
    listed = subprocess.run([sinewy, "plugins"], capture_output=True, text=True, timeout=120)
    names = {line.split()[0] for line in listed.stdout.splitlines()[1:]}
    assert {"core", "render", "input", "fonts", "collision", "audio", "anim"} <= names
    assert "thirdparty-example" not in names, listed.stdout
    run_help = subprocess.run([sinewy, "run", "--help"], capture_output=True, text=True,
                              timeout=120).stdout
    assert "--record" in run_help and "--greeting" not in run_help
    assert "example-hello" not in subprocess.run([sinewy, "--help"], capture_output=True,
                                                 text=True, timeout=120).stdout
    python = demo / "venv" / "bin" / "python"
    for tool in ("pytest", "ruff", "hypothesis"):
        found = subprocess.run([python, "-c", f"import {tool}"], capture_output=True)
        assert found.returncode != 0, f"{tool} is in the demo venv"


def test_the_demo_and_the_tests_keep_the_hi_score_out_of_the_users_home(tmp_path: Path) -> None:
    if shutil.which("make") is None:
        pytest.skip("make is missing")
    planned = subprocess.run(["make", "-n", f"DEMO={tmp_path}", "demo"], cwd=ROOT,
                             capture_output=True, text=True, timeout=60).stdout
    runs = [line for line in planned.splitlines() if "sinewy run games/invaders" in line]
    assert len(runs) == 2, planned  # with a display and without
    assert all(f"INVADERS_HISCORE={tmp_path}/invaders-hiscore.json" in run for run in runs)
    assert not Path(os.environ["INVADERS_HISCORE"]).is_relative_to(Path.home() / ".local")
