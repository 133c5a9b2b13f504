"""sinewy-collision installs alone (core, no render) into a fresh virtual environment and runs
a small game there."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

GAME = textwrap.dedent('''
    import numpy as np
    from sinewy.collision.colliders import Collider, CollisionEnter, CollisionExit, Collisions
    from sinewy.collision.debug import CollisionDebug
    from sinewy.core.app import App, Stage

    def setup(app):
        bodies = app.table("bodies", {"position": ((3,), np.float32),
                                      "velocity": ((3,), np.float32)})
        for x, v in ((-2.0, 1.0), (2.0, -1.0)):
            bodies.add(app.spawn(Collider(0.5)), position=(x, 0, 0), velocity=(v, 0, 0))

        def move(app):
            bodies.position += bodies.velocity * np.float32(app.time.fixed_dt)

        def report(app):
            for kind in (CollisionEnter, CollisionExit):
                for event in app.read(kind):
                    print(kind.__name__, app.time.frame, event.a, event.b, flush=True)

        def start(app):
            app.resource(Collisions).follow(bodies)
            app.resource(CollisionDebug).enabled = True  # no render: nothing to draw

        app.add_system(start, Stage.STARTUP)
        app.add_system(move, Stage.UPDATE)
        app.add_system(report, Stage.ANIMATION)
''')


def test_installs_alone_and_runs_a_game(tmp_path: Path) -> None:
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = venv / "bin" / "python"
    install = subprocess.run(
        [str(python), "-m", "pip", "install", "-q", "--disable-pip-version-check",
         str(ROOT / "packages" / "core"), str(ROOT / "packages" / "collision")],
        capture_output=True, text=True, timeout=900,
    )
    assert install.returncode == 0, install.stdout + install.stderr
    check = subprocess.run(
        [str(python), "-c", "import importlib.util as u; print(u.find_spec('sinewy.render'))"],
        capture_output=True, text=True, check=True,
    )
    assert check.stdout.strip() == "None"  # render is not there
    plugins = subprocess.run([str(venv / "bin" / "sinewy"), "plugins"], capture_output=True,
                             text=True)
    assert plugins.returncode == 0, plugins.stdout + plugins.stderr
    assert "collision" in plugins.stdout and "sinewy-collision" in plugins.stdout
    game = tmp_path / "game.py"
    game.write_text(GAME)
    run = subprocess.run(
        [str(venv / "bin" / "sinewy"), "run", str(game), "--headless", "--frames", "200"],
        capture_output=True, text=True, timeout=300,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    # they touch when 1 m apart: 1.5 s at 60 steps a second, and part after 2.5 s
    assert run.stdout.split("\n")[:2] == ["CollisionEnter 90 1 2", "CollisionExit 150 1 2"]
