"""robot_states: RobotExpressive as a state machine (Idle, Walking, Running, Jump), waving on an
upper-body layer, its face morphs following the script.

    sinewy run examples/robot_states.py --headless --frames 200 --size 320x240 --record out.gif

The robot (../shared/assets/gltf/threejs/RobotExpressive.glb, CC0, converted once into the
viewer's cache as ``sinewy view`` does) plays a ``StateMachine``: Idle, Walking and Running by
the ``speed`` parameter, Jump when ``jump`` is set (back to running or idle at the clip's end),
under a ``Layer`` that plays Wave on the ``Abdomen`` subtree (the upper body) by ``waving``.
``SCRIPT`` sets the parameters and a face (the head's Angry, Surprised and Sad blend shapes,
eased into ``Animator.weights`` after the graph has written them). Each state entered prints
``robot_states: state NAME at T s``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from sinewy.anim import spawn_asset
from sinewy.anim.graph import Graph, Layer, Mask, StateMachine, Transition
from sinewy.anim.player import GraphPlayer
from sinewy.anim.viewer import snw_for
from sinewy.core.app import App, Stage
from sinewy.render import Camera3D, GameObject, Material, Model, spawn_camera

ROBOT = Path(__file__).resolve().parents[2] / "shared/assets/gltf/threejs/RobotExpressive.glb"
FPS = 25  # recorded GIFs at 4 cs a frame stay small
FACES = ("Angry", "Surprised", "Sad")
# (seconds, parameters, face): from that time on
SCRIPT = [(0.0, {"speed": 0.0, "jump": 0.0, "waving": 0.0}, None),
          (0.8, {"speed": 1.0}, None),
          (1.8, {"waving": 1.0}, "Surprised"),
          (3.2, {"waving": 0.0, "speed": 2.5}, "Angry"),
          (4.4, {"jump": 1.0}, "Surprised"),
          (4.5, {"jump": 0.0}, None),
          (5.8, {"speed": 0.0}, "Sad"),
          (7.0, {"waving": 1.0}, None)]


def robot_graph() -> Graph:
    """The state machine under the waving layer."""
    states = StateMachine(
        {"Idle": "Idle", "Walking": "Walking", "Running": "Running", "Jump": "Jump"},
        [Transition("*", "Jump", 0.1, when=("jump",)),
         Transition("Jump", "Running", 0.25, when=("speed > 1.5",), at_end=True),
         Transition("Jump", "Idle", 0.3, at_end=True),
         Transition("Idle", "Walking", 0.3, when=("speed > 0.5",)),
         Transition("Walking", "Running", 0.3, when=("speed > 1.5",)),
         Transition("Running", "Walking", 0.3, when=("speed <= 1.5",)),
         Transition("Walking", "Idle", 0.3, when=("speed <= 0.5",))],
        start="Idle")
    return Graph(Layer(states, "Wave", "waving", Mask(("Abdomen",))),
                 parameters={"speed": 0.0, "jump": 0.0, "waving": 0.0})


def setup(app: App) -> None:
    """The robot, its graph, and the systems that play the script and the face."""
    app.time.fixed_dt = 1 / FPS
    spawn_camera(app, Camera3D(clear_color=(0.13, 0.15, 0.2, 1.0), far=100.0),
                 position=(2.8, 3.4, 7.6), target=(0.0, 2.1, 0.0))
    GameObject(app, Model.plane(40.0), Material(color=(0.42, 0.44, 0.4)))
    robot = spawn_asset(app, snw_for(ROBOT))
    player = GraphPlayer.in_app(app, robot_graph(), [robot])
    waving = player.parameters["waving"]
    face = np.zeros(len(FACES))
    channels = robot.loaded.asset.meshes
    names = next(m.morph_targets.channel_names for m in channels if m.morph_targets)
    order = [names.index(name) for name in FACES]
    seen: list[str] = []
    clock = {"t": 0.0, "face": None, "waving": 0.0}

    def play(app: App) -> None:
        """UPDATE: the script's parameters and face; ``waving`` eases in and out."""
        clock["t"] += app.time.fixed_dt
        for at, values, mood in SCRIPT:
            if at <= clock["t"] < at + app.time.fixed_dt:
                for name, value in values.items():
                    if name == "waving":
                        clock["waving"] = value
                    else:
                        player.set(name, value)
                clock["face"] = mood if mood is not None else clock["face"]
        step = 3.0 * app.time.fixed_dt
        waving[:] = np.clip(clock["waving"], waving - step, waving + step)
        wanted = np.array([float(clock["face"] == name) for name in FACES])
        face[:] = np.clip(wanted, face - step, face + step)

    def show(app: App) -> None:
        """ANIMATION (after the graph wrote the weights): the face; each new state said."""
        robot.animator.weights[order] = face
        state = player.state(0)
        if not seen or seen[-1] != state:
            seen.append(state)
            print(f"robot_states: state {state} at {clock['t']:.2f} s")

    def report(app: App) -> None:
        """SHUTDOWN: what ran."""
        print(f"robot_states: {app.time.frame} frames, states {' '.join(seen)}, waving "
              f"{waving[0]:.2f}, face {' '.join(f'{w:.2f}' for w in face)}")

    app.add_system(play, Stage.UPDATE)
    app.add_system(show, Stage.ANIMATION)
    app.add_system(report, Stage.SHUTDOWN)
