"""The animation plugin: every ``Animator`` component of the App's world is advanced and posed in
``Stage.ANIMATION``, all of them in one batched pass (the ``PoseBatch`` resource).

With the render plugin in the App, skinned assets spawned by ``spawn_asset`` are also skinned
each frame (on the GPU by default: ``AnimPlugin(skinning="cpu")`` uses the numpy path) and drawn.
``sinewy view FILE`` opens the character viewer.
"""

from __future__ import annotations

import argparse

import esper
from sinewy.anim import __version__
from sinewy.anim.animator import Animator
from sinewy.anim.batch import PoseBatch
from sinewy.core.app import App, Plugin, Stage, hookimpl

SKINNING = ("gpu", "cpu")


def animate(app: App) -> None:
    """The ANIMATION-stage system: the world's Animators join the App's batch, which moves every
    clock by this frame's ``dt`` and poses them all."""
    batch = app.resource(PoseBatch)
    with app.use_world():
        batch.sync(animator for _, animator in esper.get_component(Animator))
    batch.advance(app.time.dt)


class AnimPlugin(Plugin):
    """Animation: samples clips and poses skeletons each frame (``Animator`` components), and
    with sinewy-render skins and draws spawned assets (``skinning``: ``"gpu"`` or ``"cpu"``)."""

    name = "anim"
    version = __version__

    def __init__(self, skinning: str = "gpu") -> None:
        if skinning not in SKINNING:
            raise ValueError(f"AnimPlugin: skinning {skinning!r}, expected one of {SKINNING}")
        self.skinning = skinning

    @hookimpl
    def sinewy_build(self, app: App) -> None:
        """The ``PoseBatch`` resource and the animation system (and skinned drawing when the
        render plugin is in the App)."""
        app.insert_resource(PoseBatch(app.arena, compute_world=self.skinning == "cpu"))
        app.add_system(animate, Stage.ANIMATION)
        if _has_render(app):
            from sinewy.anim.drawing import install

            install(app, self.skinning)

    @hookimpl
    def sinewy_cli_commands(self, subparsers: argparse._SubParsersAction) -> None:
        """``sinewy view FILE``: the character viewer."""
        from sinewy.anim.viewer import add_view_command

        add_view_command(subparsers)


def _has_render(app: App) -> bool:
    return any(plugin.name == "render" for plugin in app.plugins)
