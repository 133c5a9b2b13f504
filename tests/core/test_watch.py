"""Hot reload: the Watcher reloads a file when its time or size changes, keeps the old one (and
says so once) when the reload fails, and waits for a file that an editor removed mid-save."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from sinewy.core.app import App, Stage
from sinewy.core.watch import Watcher, watch_file

ROOT = Path(__file__).resolve().parents[2]


def touch(path: Path, text: str, step: int) -> None:
    path.write_text(text)
    os.utime(path, ns=(step * 10**9, step * 10**9))  # a distinct time, whatever the clock


def test_a_change_reloads_and_a_failure_keeps_the_old_one(tmp_path: Path, capsys) -> None:
    config = tmp_path / "speed.txt"
    touch(config, "1.0", 1)
    loaded = {"speed": float(config.read_text())}
    watcher = Watcher(interval=0.0)
    watcher.watch(config, lambda path: loaded.update(speed=float(path.read_text())))
    assert watcher.poll() == [] and loaded["speed"] == 1.0  # nothing changed yet
    touch(config, "2.5", 2)
    assert watcher.poll() == [config.resolve()] and loaded["speed"] == 2.5
    touch(config, "fast", 3)  # a bad file: the old value stays, one message
    watcher.poll()
    watcher.poll()
    assert loaded["speed"] == 2.5 and len(watcher.errors) == 1
    assert "speed.txt: not reloaded, kept the previous one" in capsys.readouterr().err
    config.unlink()  # mid-save: nothing happens until it is back
    assert watcher.poll() == [] and loaded["speed"] == 2.5
    touch(config, "4.0", 4)
    watcher.poll()
    assert loaded["speed"] == 4.0 and watcher.reloaded == 2


def test_polls_wait_for_the_interval(tmp_path: Path) -> None:
    path = tmp_path / "a"
    touch(path, "x", 1)
    calls = []
    watcher = Watcher(interval=3600)
    watcher.watch(path, calls.append)
    watcher.poll(force=True)
    touch(path, "y", 2)
    assert watcher.poll() == [] and calls == []  # within the hour: not looked at
    assert watcher.poll(force=True) == [path.resolve()] and calls == [path.resolve()]


def test_watch_file_needs_a_watching_app(tmp_path: Path) -> None:
    app = App(headless=True)
    watch_file(app, tmp_path / "x", print)  # no Watcher: nothing, no error
    app.insert_resource(Watcher())
    watch_file(app, tmp_path / "x", print, what="thing")
    assert app.resource(Watcher).files == [(tmp_path / "x").resolve()]


GAME = '''
from pathlib import Path
from sinewy.core.app import App, Stage
from sinewy.input import Actions, InputPlugin

KEYS = Path(__file__).with_name("keys.toml")

def edit(app):
    frame = app.time.frame
    if frame == 5:
        KEYS.write_text('[actions]\\nfire = ["f"]\\n')
    if frame == 15:
        KEYS.write_text('[actions]\\nfire = [oops\\n')  # a typo mid-game
    if frame in (4, 14, 24):
        print("fire is", app.resource(Actions).bindings("fire"))

def setup(app):
    app.add_plugin(InputPlugin(actions=KEYS))
    app.add_system(edit, Stage.RENDER)
'''


def test_sinewy_run_watch_rebinds_an_edited_action_map(tmp_path: Path) -> None:
    (tmp_path / "keys.toml").write_text('[actions]\nfire = ["space"]\n')
    (tmp_path / "game.py").write_text(GAME)
    script = ("import functools, sys; from sinewy.core import cli, watch; "  # poll every frame
              "cli.Watcher = functools.partial(watch.Watcher, interval=0.0); "
              "sys.exit(cli.main(sys.argv[1:]))")
    done = subprocess.run([sys.executable, "-c", script, "run", str(tmp_path / "game.py"),
                           "--headless", "--frames", "25", "--watch", "--plugins", "input"],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == ["fire is ('space',)", "fire is ('f',)", "fire is ('f',)"]
    assert done.stderr.count("keys.toml: not reloaded, kept the previous one") == 1


def test_without_watch_nothing_reloads(tmp_path: Path) -> None:
    app = App(headless=True)
    app.add_system(lambda app: None, Stage.UPDATE)
    app.run(frames=2)
    assert not app.has_resource(Watcher)
