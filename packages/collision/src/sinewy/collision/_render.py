"""What collision uses of sinewy-render, where it is installed (collision works without it)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

try:
    from sinewy.render.graphics import GraphicsObject
    from sinewy.render.transform import Transform, Transforms
except ImportError:  # sinewy-render is not installed: colliders follow tables only
    GraphicsObject = Transform = Transforms = None

if TYPE_CHECKING:
    from sinewy.core.app import App


def transforms(app: App) -> Any:
    """The App's ``Transforms`` resource, or None without the render plugin."""
    if Transforms is None or not app.has_resource(Transforms):
        return None
    return app.resource(Transforms)
