"""Run sinewy gears headless at 160 x 120 and print, as one JSON line, its score, health, the
SHA-256 of each rendered frame, the hero's feet and the screen at the end: ``python
gears_hashes.py SESSION.jsonl`` replays a recording; ``--record OUT.jsonl FRAMES`` lets the
computer player play FRAMES frames, recorded. A fresh process per run, as a player's run is:
the replay tests compare runs of this."""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
GAME = ROOT / "games" / "gears"
sys.path.insert(0, str(GAME.parent))


def main(argv: list[str]) -> None:
    from gears import game
    from gears.bodies import Bodies
    from gears.world import Game, Screen
    from sinewy.core.app import App
    from sinewy.core.plugin import DefaultPlugins
    from sinewy.input import InputPlugin
    from sinewy.render import Recorder, RenderSettings

    class FrameHashes(Recorder):
        def __init__(self) -> None:
            super().__init__()
            self.hashes: list[str] = []

        def offer(self, frame_reader) -> None:
            self.hashes.append(hashlib.sha256(frame_reader().tobytes()).hexdigest())

    frames = None
    if argv[0] == "--record":
        options, frames = {"record": Path(argv[1])}, int(argv[2])
    else:
        options = {"replay": Path(argv[0])}
    app = App([DefaultPlugins(), InputPlugin(**options)], headless=True, game_dir=GAME)
    with app.use_world():
        game.setup(app)
    app.insert_resource(RenderSettings(160, 120))
    hashes = FrameHashes()
    app.insert_resource(hashes, as_type=Recorder)
    app.run(frames=frames)
    state = app.resource(Game)
    feet = app.resource(Bodies).feet[0].tolist()
    print(json.dumps({"score": state.score, "health": state.health, "hashes": hashes.hashes,
                      "feet": feet, "screen": app.state(Screen).name}))


if __name__ == "__main__":
    main(sys.argv[1:])
