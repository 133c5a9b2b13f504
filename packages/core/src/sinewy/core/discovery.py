"""Discovery: the installed plugins, found through the entry-point group ``sinewy.plugins``
(the entry-point name is the plugin's name), loaded without raising (``discover``) or one by
one (``load_entry_point``)."""

from __future__ import annotations

from dataclasses import dataclass
from importlib.metadata import EntryPoint, entry_points

from sinewy.core.plugin import Plugin, PluginError, PluginLoadError, _one_line

GROUP = "sinewy.plugins"


@dataclass
class PluginInfo:
    """One installed entry point of ``sinewy.plugins``: the plugin, or why it did not load."""

    name: str
    distribution: str
    version: str
    plugin: Plugin | None = None
    error: PluginLoadError | None = None


def installed_entry_points() -> dict[str, EntryPoint]:
    """The installed ``sinewy.plugins`` entry points by name (none of them imported)."""
    return {ep.name: ep for ep in entry_points(group=GROUP)}


def load_entry_point(ep: EntryPoint) -> Plugin:
    """Import the plugin behind ``ep`` and instantiate it; ``PluginLoadError`` when that fails."""
    distribution = ep.dist.name if ep.dist else "an unknown distribution"
    try:
        obj = ep.load()
        plugin = obj() if isinstance(obj, type) else obj
    except Exception as exc:
        raise PluginLoadError(
            f"plugin {ep.name!r} from {distribution} failed to load "
            f"({ep.value}): {_one_line(exc)}",
            plugin=ep.name,
            distribution=distribution,
            reason=_one_line(exc),
        ) from exc
    if not isinstance(plugin, Plugin):
        reason = (
            f"entry point {ep.value} gives {type(plugin).__name__}, "
            f"expected a sinewy.core.plugin.Plugin subclass"
        )
        raise PluginLoadError(
            f"plugin {ep.name!r} from {distribution}: {reason}",
            plugin=ep.name,
            distribution=distribution,
            reason=reason,
        )
    plugin.name = ep.name
    if ep.dist and not plugin.distribution:
        plugin.distribution = ep.dist.name
    try:
        plugin.requirements  # noqa: B018 (well-formed ``requires``)
    except PluginError as exc:
        reason = str(exc).removeprefix(f"plugin {ep.name!r}: ")
        raise PluginLoadError(
            f"plugin {ep.name!r} from {distribution}: {reason}",
            plugin=ep.name,
            distribution=distribution,
            reason=reason,
        ) from None
    return plugin


def discover() -> list[PluginInfo]:
    """Every installed ``sinewy.plugins`` entry point, loaded, sorted by name; failures are kept
    (``info.error``) rather than raised."""
    infos = []
    for name, ep in sorted(installed_entry_points().items()):
        dist, version = (ep.dist.name, ep.dist.version) if ep.dist else ("?", "?")
        info = PluginInfo(name, dist, version)
        try:
            info.plugin = load_entry_point(ep)
        except PluginLoadError as exc:
            info.error = exc
        infos.append(info)
    return infos
