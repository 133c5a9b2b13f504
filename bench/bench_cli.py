"""Start-up: ``cli.start.sinewy``, ``cli.start.fbx``, ``cli.start.view`` (``--help`` of each
command) and ``cli.first_frame`` (``sinewy run games/invaders --headless --frames 1``), seconds
of CPU time of the whole process (user + system, every thread), best of rounds; wall time in
the params. Baseline: the issue's goal (0.3 s, 1.5 s for the first frame), so a ratio >= 1 is
the goal met; a bare interpreter (``python -c pass``, the floor) is measured in the same run and
given in the params.

Measured as users run them, with bytecode caches (kept under build/pycache through
PYTHONPYCACHEPREFIX: the virtualenv is not touched), and without (an empty cache folder and
PYTHONDONTWRITEBYTECODE: every module compiled from source, as this workspace runs), in the
params.

    .venv/bin/python bench/bench_cli.py
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

from _common import ROOT, best_time, record

BIN = Path(sys.executable).parent
COMMANDS = {
    "cli.start.sinewy": [str(BIN / "sinewy"), "--help"],
    "cli.start.fbx": [str(BIN / "sinewy-fbx"), "--help"],
    "cli.start.view": [str(BIN / "sinewy"), "view", "--help"],
    "cli.first_frame": [str(BIN / "sinewy"), "run", str(ROOT / "games" / "invaders"),
                        "--headless", "--frames", "1"],
}
GOALS = {"cli.first_frame": 1.5}


def environment(cache: Path | None) -> dict[str, str]:
    """The process environment with bytecode caches in ``cache`` (None: no caches at all)."""
    env = dict(os.environ)
    if cache is None:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
        env["PYTHONPYCACHEPREFIX"] = tempfile.mkdtemp(prefix="sinewy-nocache-")
    else:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(cache)
    return env


def measure(command: list[str], env: dict[str, str], repeat: int) -> float:
    return best_time(lambda: _run(command, env), repeat=repeat)


def _run(command: list[str], env: dict[str, str]) -> None:
    import subprocess

    subprocess.run(command, env=env, check=True, capture_output=True, timeout=120)


def main() -> None:
    cache = ROOT / "build" / "pycache"
    cached_env, bare = environment(cache), [sys.executable, "-c", "pass"]
    for command in COMMANDS.values():
        _run(command, cached_env)  # fills the caches
    baseline = measure(bare, cached_env, repeat=7)
    for name, command in COMMANDS.items():
        cached = measure(command, cached_env, repeat=5)
        uncached = measure(command, environment(None), repeat=3)
        goal = GOALS.get(name, 0.3)
        record(name, cached, "s", "the goal", goal,
               {"bare_interpreter_s": float(baseline),
                "command": " ".join([Path(command[0]).name, *command[1:]]).replace(str(ROOT), "."),
                "bytecode_caches": True,
                "without_bytecode_caches_s": float(uncached),
                "without_bytecode_caches_wall_s": uncached.wall})


if __name__ == "__main__":
    main()
