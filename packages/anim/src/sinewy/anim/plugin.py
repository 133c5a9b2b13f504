"""The animation plugin: every ``Animator`` component of the App's world is advanced and posed in
``Stage.ANIMATION``, all of them in one batched pass (the ``PoseBatch`` resource).

With the render plugin in the App, skinned assets spawned by ``spawn_asset`` are also skinned
each frame (on the GPU by default: ``AnimPlugin(skinning="cpu")`` uses the numpy path) and drawn.
``sinewy anim view FILE`` (also ``sinewy view``) opens the character viewer.
"""

from __future__ import annotations

import argparse

import esper
from sinewy.anim.animator import Animator
from sinewy.anim.batch import PoseBatch
from sinewy.core.app import App, Order, Stage
from sinewy.core.console import add_plugin_commands
from sinewy.core.plugin import Plugin, hookimpl

SKINNING = ("gpu", "cpu")


def animate(app: App) -> None:
    """The ANIMATION-stage system: the world's Animators join the App's batch, which moves every
    clock by this frame's ``dt`` and poses them all; graph players' events are sent."""
    batch = app.resource(PoseBatch)
    with app.use_world():
        batch.sync(animator for _, animator in esper.get_component(Animator))
    batch.advance(app.time.dt)
    for driver in batch.drivers:  # graph players' clip events of this frame
        for event in getattr(driver, "events", ()):
            app.send(event)


class AnimPlugin(Plugin):
    """Animation: samples clips and poses skeletons each frame (``Animator`` components), and
    with sinewy-render skins and draws spawned assets (``skinning``: ``"gpu"`` or ``"cpu"``)."""

    name = "anim"
    distribution = "sinewy-anim"

    def __init__(self, skinning: str = "gpu") -> None:
        if skinning not in SKINNING:
            raise ValueError(f"AnimPlugin: skinning {skinning!r}, expected one of {SKINNING}")
        self.skinning = skinning

    @hookimpl
    def sinewy_build(self, app: App) -> None:
        """The ``PoseBatch`` resource and the animation system, early in ANIMATION (game systems
        of the stage see this frame's poses); skinned drawing when the render plugin is in."""
        app.insert_resource(PoseBatch(app.arena, compute_world=self.skinning == "cpu"))
        app.add_system(animate, Stage.ANIMATION, order=Order.EARLY)
        if any(plugin.name == "render" for plugin in app.plugins):
            from sinewy.anim import attach, drawing

            drawing.install(app, self.skinning)
            attach.install(app)

    @hookimpl
    def sinewy_cli_commands(self, subparsers: argparse._SubParsersAction) -> None:
        """``sinewy anim pose`` and ``sinewy anim view`` (also ``sinewy-anim``); the viewer is
        also ``sinewy view``."""
        from sinewy.anim.cli import DESCRIPTION, add_commands  # the CLI reads assets and OBJ
        from sinewy.anim.viewer import add_view_command

        add_plugin_commands(subparsers, "anim", DESCRIPTION, add_commands)
        add_view_command(subparsers)
