"""input_replay: move a player with the keyboard, record the session, replay it exactly.

    sinewy run examples/input_replay.py --record-input session.jsonl    # play in a window
    sinewy run examples/input_replay.py --headless --replay-input session.jsonl
    sinewy run examples/input_replay.py --headless --frames 60 --input-script script.jsonl

Arrows or WASD move, space or the left mouse button jumps, escape quits. The bindings are the
game's defaults (bound in STARTUP); ``--input-actions keys.toml`` overrides them. At shutdown it
prints the frames run, where the player ended and a digest of its state after every frame: a
replay of a recording prints the same line as the session that made it.
"""

from __future__ import annotations

import hashlib
import struct

from sinewy.core.app import App, Stage
from sinewy.input.actions import Actions

SPEED = 4.0  # metres per second
DEFAULT_BINDINGS = {
    "left": ["left", "a"],
    "right": ["right", "d"],
    "down": ["down", "s"],
    "up": ["up", "w"],
    "jump": ["space", "mouse_left"],
    "quit": ["escape"],
}


class Player:
    """The player's position and jump count, and a running digest of them per frame."""

    def __init__(self) -> None:
        self.x = 0.0
        self.y = 0.0
        self.jumps = 0
        self.digest = hashlib.sha256()


def setup(app: App) -> None:
    player = Player()

    def bind_defaults(app: App) -> None:
        actions = app.resource(Actions)
        for action, controls in DEFAULT_BINDINGS.items():
            actions.rebind(action, *controls)

    def move(app: App) -> None:
        actions = app.resource(Actions)
        step = SPEED * app.time.fixed_dt
        player.x += actions.axis("left", "right") * step
        player.y += actions.axis("down", "up") * step
        player.jumps += actions.step_pressed("jump")  # once per press, however many steps

    def per_frame(app: App) -> None:
        actions = app.resource(Actions)
        if actions.pressed("quit"):
            app.exit()
        player.digest.update(struct.pack("<ddq", player.x, player.y, player.jumps))

    def report(app: App) -> None:
        print(
            f"input_replay: {app.time.frame} frames, player at ({player.x:.4f}, {player.y:.4f}), "
            f"{player.jumps} jumps, digest {player.digest.hexdigest()[:16]}"
        )

    app.add_system(bind_defaults, Stage.STARTUP)
    app.add_system(move, Stage.UPDATE)
    app.add_system(per_frame, Stage.COLLISION)
    app.add_system(report, Stage.SHUTDOWN)
