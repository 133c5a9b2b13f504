"""The sinewy plugin hooks (pluggy project ``"sinewy"``); implement them with
``sinewy.core.plugin.hookimpl``.

Every hook is named ``sinewy_*``. Hooks run at build, startup and shutdown and while the command
line is set up, never per frame: per-frame work is a system (``app.add_system``). Unless a
docstring says *firstresult*, every implementation runs, in requirement order (a plugin's
requirements before the plugin). The App calls ``sinewy_build`` and ``sinewy_startup`` plugin by
plugin in that order and ``sinewy_shutdown`` in the reverse order, so that a failure is pinned on
its plugin (``tryfirst``/``trylast`` and hook wrappers do not apply to these three). The others
are called through pluggy (``app.plugin_manager.hook.<name>``, the command line's manager for
``sinewy_cli_commands`` and ``sinewy_run_options``); an exception raised by an implementation is
reported as a ``PluginLoadError`` naming its plugin.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pluggy

if TYPE_CHECKING:
    from collections.abc import Callable

    from sinewy.core.app import App

PROJECT = "sinewy"

hookspec = pluggy.HookspecMarker(PROJECT)


@hookspec
def sinewy_build(app: App) -> None:
    """Called once per plugin while the App is built (before the first frame), requirements first.

    Add systems, resources and tables here. An exception is reported as a ``PluginLoadError``
    naming the plugin and its distribution. Every implementation runs.
    """


@hookspec
def sinewy_startup(app: App) -> None:
    """Called once when ``app.run()`` (or the first ``app.update()``) starts, requirements first.

    Runs before the STARTUP systems, inside the App's esper world: open windows, contexts,
    devices. Every implementation runs. An exception is reported as a ``PluginLoadError`` naming
    the plugin; the plugins started before it are shut down, the later ones never start.
    """


@hookspec
def sinewy_shutdown(app: App) -> None:
    """Called once when the App stops (``exit()``, ``frames=N`` reached, or an error), dependents
    first (reverse requirement order), for each plugin whose ``sinewy_startup`` ran.

    Runs after the SHUTDOWN systems: release what ``sinewy_startup`` acquired. Every
    implementation runs.
    """


@hookspec
def sinewy_cli_commands(subparsers: argparse._SubParsersAction) -> None:
    """Called while the ``sinewy`` command line is built: add ``sinewy <command>`` sub-commands.

    A plugin adds its commands as ``sinewy <plugin> COMMAND`` with
    ``sinewy.core.console.add_plugin_commands`` (the same parser is its ``sinewy-<plugin>``
    script). Give each sub-parser a ``func=callable(options) -> int`` default
    (``set_defaults``); its return value is the exit status. Every implementation runs.
    """


@hookspec
def sinewy_run_options(parser: argparse.ArgumentParser) -> None:
    """Called while the ``sinewy run`` parser is built: add options (such as ``--record``).

    The options of every installed plugin are parsed; one given to a run that leaves its plugin
    out is an error naming the plugin. Every implementation runs.
    """


@hookspec
def sinewy_configure(app: App, options: argparse.Namespace) -> None:
    """Called by ``sinewy run`` once the game is set up and the App is built (so the resources of
    ``sinewy_build`` exist), before startup: apply the options of ``sinewy_run_options``.

    Every implementation runs.
    """


@hookspec(firstresult=True)
def sinewy_load_game(path: Path) -> Callable[[App], Any] | None:
    """Called by ``sinewy run PATH`` to turn PATH into a game: return ``setup(app)`` for paths the
    plugin understands (say, an asset viewer for ``.snw`` files), else None. ``setup`` runs before
    the App is built, so it may add plugins as well as systems, tables and entities. The App's
    ``game_dir`` is PATH's folder (PATH itself when it is a folder).

    *firstresult*: the first non-None result wins; when every plugin returns None, core loads
    PATH as a Python module or folder (``setup(app)`` or ``GamePlugin``).
    """
