"""FontsPlugin: the ``Texts`` resource and the system that lays out changed texts each frame."""

from __future__ import annotations

from sinewy.core.app import App, Order, Stage
from sinewy.core.plugin import Plugin, hookimpl
from sinewy.fonts.text import Texts
from sinewy.render.sprites import Sprites
from sinewy.render.transform import Transforms


def text_system(app: App) -> None:
    """RENDER: lay out the texts changed since the last frame into their glyphs' sprite rows."""
    app.resource(Texts).update(app.time.alpha)


class FontsPlugin(Plugin):
    """Text on screen: ``Text`` components drawn through render's instanced sprites by every 2D
    camera. Resource: ``Texts`` (the glyph pools)."""

    name = "fonts"
    distribution = "sinewy-fonts"
    requires = ("render",)

    @hookimpl
    def sinewy_build(self, app: App) -> None:
        app.insert_resource(
            Texts(app.resource(Sprites), world=app.world, transforms=app.resource(Transforms))
        )
        # after the game's RENDER systems, before the draw
        app.add_system(text_system, Stage.RENDER, order=Order.LATE)
