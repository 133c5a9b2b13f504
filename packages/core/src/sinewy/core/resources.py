"""The error for a missing resource, which says which plugin inserts it and when."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING

from sinewy.core.discovery import installed_entry_points
from sinewy.core.errors import SinewyError

if TYPE_CHECKING:
    from sinewy.core.plugin import Plugin


class MissingResourceError(SinewyError, KeyError):
    """``app.resource(T)`` for a type that was never inserted (the message says who inserts it)."""

    def __str__(self) -> str:
        return str(self.args[0])


def missing_resource(
    kind: type, plugins: Sequence[Plugin], resources: Iterable[type], state: str
) -> str:
    """The message for ``app.resource(kind)`` when ``kind`` is missing: which plugin (and pip
    distribution) inserts it, whether the App has that plugin, and, before the App is built
    (``state`` "new"), that plugins insert their resources when they build, after ``setup``."""
    inserted = ", ".join(sorted(t.__name__ for t in resources))
    name = kind.__name__
    provider = _provider(kind, plugins)
    if provider is None:
        message = f"App has no {name} resource (inserted: {inserted})"
    elif provider[2]:
        message = (f"App has no {name} resource yet: plugin {provider[0]!r} ({provider[1]}) "
                   f"inserts it (inserted so far: {inserted})")
    else:
        message = (f"App has no {name} resource: it comes from plugin {provider[0]!r} "
                   f"({provider[1]}), which this App does not have: add it, or use "
                   f"DefaultPlugins / App(discover=True)")
    if state == "new":
        message += (f"; plugins insert their resources when the App is built, after setup(app) "
                    f"ran: use {name} in a system (app.add_system(fn, Stage.STARTUP) for once "
                    f"at start)")
    return message


def _provider(kind: type, plugins: Sequence[Plugin]) -> tuple[str, str, bool] | None:
    """(plugin, distribution, in the App) of the plugin whose package defines ``kind``: one of
    ``plugins``, else an installed entry point (read without importing it). Core's own types
    (such as ``Window``, which render inserts) name no plugin."""
    module = kind.__module__

    def owns(plugin_module: str) -> bool:
        package = plugin_module.rpartition(".")[0] or plugin_module
        return package != "sinewy.core" and (module == package or
                                             module.startswith(package + "."))

    for plugin in plugins:
        if owns(type(plugin).__module__):
            return plugin.name, plugin.distribution or "no distribution", True
    for ep in installed_entry_points().values():
        if owns(ep.module):
            return ep.name, ep.dist.name if ep.dist else "an unknown distribution", False
    return None
