"""The viewer's parameter keys: ``sinewy view FILE --blend`` (or ``--graph FILE.toml``).

With ``--blend`` every instance plays a graph built from the asset's clips: a 1D blend space
over the clips (clip k at speed k) under an additive layer of the last clip (masked to the
first node named like "spine" and its subtree, when there is one), and, when the skeleton has
a neck with a head under it, look-at on them. ``--graph`` plays a graph file instead (its
``speed`` and ``layer`` parameters, where it has them, take the keys). Keys: ] and [ move
``speed`` up and down by 0.25, L turns ``layer`` on and off, M makes the head follow the mouse
(a point in front of the character, moving with the cursor across the window).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .graph import Add, BlendSpace1D, ClipNode, Graph, Mask
from .graphfile import load_graph
from .ik import AimIK
from .player import GraphPlayer

KEYS = {"speed_up": ["right_bracket"], "speed_down": ["left_bracket"], "layer": ["l"],
        "look": ["m"]}
STEP = 0.25


def default_graph(asset: Any) -> Graph:
    """A blend space over ``asset``'s clips with the last one as a masked additive layer."""
    clips = [clip.name for clip in asset.clips]
    if not clips:
        raise ValueError("--blend: the asset has no clips to blend")
    space = BlendSpace1D("speed", [(float(k), name) for k, name in enumerate(clips)])
    spine = _named(asset.nodes.names, "spine")
    mask = None if spine is None else Mask((asset.nodes.names[spine],))
    layer = Add(space, ClipNode(clips[-1], additive=True), "layer", mask)
    return Graph(layer, parameters={"speed": 0.0, "layer": 0.0})


def _named(names: list[str], part: str) -> int | None:
    found = [i for i, name in enumerate(names) if part in name.lower()]
    return found[0] if found else None


@dataclass
class GraphControls:
    """Resource: the viewer's graph player, its look-at pass and what the keys set."""

    player: GraphPlayer
    look: AimIK | None
    size: tuple[int, int]
    reach: float
    following: bool = False

    def nudge(self, name: str, amount: float) -> float | None:
        """Add ``amount`` to parameter ``name`` (if the graph has it); its new value."""
        if name not in self.player.parameters:
            return None
        values = self.player.parameters[name]
        values += amount
        return float(values[0])

    def aim_at_cursor(self, cursor: tuple[float, float], head: np.ndarray) -> None:
        """Point the look-at at the spot in front of the head that the cursor stands for."""
        if self.look is None:
            return
        u = 2 * cursor[0] / max(self.size[0], 1) - 1
        v = 1 - 2 * cursor[1] / max(self.size[1], 1)
        self.look.target[:] = head + np.array([u, v, 1.0]) * self.reach


def install(app: Any, viewer: Any, asset: Any, graph: Path | None,
            size: tuple[int, int]) -> GraphControls:
    """The graph on the viewer's instances and the parameter keys' system."""
    from sinewy.core.app import Stage

    played = default_graph(asset) if graph is None else load_graph(graph)
    for instance in viewer.instances:
        instance.animator.play(None)  # the graph poses them: no clip to sample under it
    player = GraphPlayer.in_app(app, played, viewer.instances)
    names = list(asset.nodes.names)
    neck, head = _named(names, "neck"), _named(names, "head")
    look = None
    if neck is not None and head is not None and asset.nodes.parents[head] == neck:
        look = AimIK([i.animator for i in viewer.instances], [names[neck], names[head]],
                     batch=player.batch, limit=1.2)
        look.weight[:] = 0.0
    controls = GraphControls(player, look, size, reach=max(viewer.distance * 0.3, 1e-3))
    app.insert_resource(controls)
    app.add_system(_start, Stage.STARTUP)
    app.add_system(_keys, Stage.UPDATE)
    viewer.say(f"graph: parameters {', '.join(player.parameters) or 'none'}; keys ] [ speed, "
               f"L layer, M look-at{'' if look else ' (no neck and head here)'}")
    return controls


def _start(app: Any) -> None:
    from .viewer import _actions

    actions = _actions(app)
    if actions is not None:
        for action, controls in KEYS.items():
            actions.bind(action, *controls)


def _keys(app: Any) -> None:
    """UPDATE: ] [ move ``speed``, L toggles ``layer``, M the head following the cursor."""
    from .viewer import Viewer, _actions

    controls, viewer = app.resource(GraphControls), app.resource(Viewer)
    actions = _actions(app)
    if actions is None:
        return
    pressed = actions.step_pressed
    for action, amount in (("speed_up", STEP), ("speed_down", -STEP)):
        if pressed(action):
            value = controls.nudge("speed", amount)
            if value is not None:
                viewer.say(f"speed parameter {value:.2f}")
    if pressed("layer") and "layer" in controls.player.parameters:
        values = controls.player.parameters["layer"]
        values[:] = 0.0 if values[0] > 0 else 1.0
        viewer.say(f"layer {'on' if values[0] > 0 else 'off'}")
    if pressed("look") and controls.look is not None:
        controls.following = not controls.following
        controls.look.weight[:] = 1.0 if controls.following else 0.0
        viewer.say(f"look-at {'on' if controls.following else 'off'}")
    if controls.following and controls.look is not None:
        from sinewy.input.state import InputState

        head = controls.player.animators[0].world[controls.look.chain[-1], :3, 3]
        controls.aim_at_cursor(app.resource(InputState).cursor, head)
