"""character: a converted character spawned twice, playing its clips with crossfades.

    sinewy-fbx convert ../shared/assets/fbx/ufbx/maya_kenney_character_7700_binary.fbx \\
        -o build/kenney.snw
    sinewy run examples/character.py --headless --frames 120 --record build/character.gif

``spawn_asset`` loads the file once (however many instances), finds a relative path in the
game's folder, this file's (``../build/kenney.snw``; the ``SINEWY_CHARACTER`` environment
variable names another), and gives each instance an ``Animator``: the two characters play at
their own times and speeds, and every 1.5 s the first crossfades to its next clip (the rest pose
after the last).
"""

from __future__ import annotations

import os

from sinewy.anim import spawn_asset
from sinewy.core.app import App, Stage
from sinewy.render import Camera3D, GameObject, Material, Model, spawn_camera

CHARACTER = os.environ.get("SINEWY_CHARACTER", "../build/kenney.snw")
SWITCH_EVERY = 1.5  # seconds


def setup(app: App) -> None:
    """Spawn the scene and the clip-switching system."""
    spawn_camera(app, Camera3D(clear_color=(0.12, 0.14, 0.2, 1.0), far=200.0),
                 position=(1.25, 2.8, 7.0), target=(1.25, 1.7, 0.0))
    GameObject(app, Model.plane(200.0), Material(color=(0.4, 0.42, 0.38)))
    hero = spawn_asset(app, CHARACTER, clip=0)
    friend = spawn_asset(app, CHARACTER, position=(2.5, 0.0, -1.0), clip=0, time=0.4, speed=0.5)
    choices = [*hero.animator.clips, None]  # every clip, then the rest pose
    state = {"next": 1, "clock": 0.0, "switches": 0}

    def switch(app: App) -> None:
        """UPDATE: every SWITCH_EVERY seconds the hero crossfades to its next clip."""
        state["clock"] += app.time.fixed_dt
        if state["clock"] >= SWITCH_EVERY:
            state["clock"] -= SWITCH_EVERY
            hero.animator.play(choices[state["next"] % len(choices)], crossfade=0.3)
            state["next"] += 1
            state["switches"] += 1

    def report(app: App) -> None:
        """SHUTDOWN: say what played."""
        clip = hero.animator.clip
        print(f"character: {app.time.frame} frames, {state['switches']} clip switches, hero "
              f"playing {clip.name if clip else 'the rest pose'}, friend at "
              f"{friend.animator.time:.2f} s of {friend.animator.clip.name}")

    app.add_system(switch, Stage.UPDATE)
    app.add_system(report, Stage.SHUTDOWN)
