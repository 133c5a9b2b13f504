"""Fixtures of the game tests: the games folder on the path, and Apps of sinewy invaders built
the way ``sinewy run games/invaders --headless`` builds them, with a private hi-score file."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
GAME = ROOT / "games" / "invaders"
sys.path.insert(0, str(GAME.parent))  # import invaders.<module>
sys.path.insert(0, str(Path(__file__).parent))  # driving: helpers of the tests


@pytest.fixture
def hiscore(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A hi-score file of this test only (none there yet), and no user key bindings."""
    path = tmp_path / "data" / "hiscore.json"
    monkeypatch.setenv("INVADERS_HISCORE", str(path))
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    return path


@pytest.fixture
def invaders(headless: None, hiscore: Path) -> Iterator[Callable[..., object]]:
    """``invaders(source, size=(224, 256), plugins=())``: a built App of the game, started, its
    input from ``source`` (an ``InputSource``; None lets the computer player play), with
    ``plugins`` in place of the installed ones of their names. Shut down after the test."""
    from invaders import game
    from sinewy.core.app import App
    from sinewy.core.plugin import DefaultPlugins
    from sinewy.input import InputPlugin
    from sinewy.render import RenderSettings

    made: list[App] = []

    def make(source=None, *, size: tuple[int, int] = (224, 256), plugins=(), **input_options):
        app = App([DefaultPlugins(), InputPlugin(source, **input_options), *plugins],
                  headless=True, game_dir=GAME)
        with app.use_world():
            game.setup(app)
        app.insert_resource(RenderSettings(*size))
        app.startup()
        made.append(app)
        return app

    yield make
    for app in made:
        app.shutdown()


