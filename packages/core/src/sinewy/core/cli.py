"""The ``sinewy`` command: ``plugins``, ``run PATH``, ``asset info``, and plugins' commands.

``sinewy run PATH [--headless] [--frames N] [--plugins NAMES] [--list-systems]`` runs a game.
PATH is a ``.py`` module or a folder with ``game.py`` (or ``__main__.py``, imported as a module of
the folder's package, so relative imports work); the module exposes ``setup(app)`` (adds plugins,
systems, tables and entities), or a ``Plugin`` subclass named ``GamePlugin``, or both (the plugin
is added first). A plugin may load other kinds of PATH through ``sinewy_load_game``. The App gets
every installed plugin (or only those named by ``--plugins`` and what they require), and the
game's folder as ``app.game_dir``. ``--list-systems`` prints the schedule instead of running.

A plugin's own commands are ``sinewy <plugin> COMMAND`` (``sinewy_cli_commands``, see
``sinewy.core.console.add_plugin_commands``). Errors (missing path, no entry function, plugin
failures) print one line and exit 2.
"""

from __future__ import annotations

import argparse
import functools
import importlib.machinery
import importlib.util
import inspect
import re
import signal
import sys
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

from sinewy.core.app import App, Order
from sinewy.core.assets import AssetFormatError
from sinewy.core.console import console_main
from sinewy.core.discovery import PluginInfo, discover
from sinewy.core.errors import SinewyError
from sinewy.core.paths import MissingFileError, UserFileError
from sinewy.core.plugin import CorePlugin, Plugin, PluginError, PluginLoadError
from sinewy.core.registry import call_hook, plugin_manager, register
from sinewy.core.schedule import Stage
from sinewy.core.watch import Watcher, poll_watched

GameSetup = Callable[[App], Any]
_GAME_PREFIX = "_sinewy_game_"


class GameError(SinewyError):
    """PATH is not a game sinewy can run (the message names the file and what was expected)."""


@console_main
def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sinewy`` console script; returns the exit status."""
    infos = discover()
    parser = build_parser(infos)
    options = parser.parse_args(argv)
    if not hasattr(options, "func"):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(options.func(options) or 0)
    except (GameError, PluginError) as exc:
        print("sinewy: error: " + " ".join(str(exc).split()), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


def build_parser(infos: list[PluginInfo]) -> argparse.ArgumentParser:
    """The ``sinewy`` parser with the commands and ``run`` options of the loaded plugins, called
    through one plugin manager; a plugin whose hooks do not fit the specs, or whose hook fails
    here, is marked failed in ``infos`` and left out."""
    loaded = [info.plugin for info in infos if info.plugin is not None]
    if not any(isinstance(plugin, CorePlugin) for plugin in loaded):
        loaded.insert(0, CorePlugin())
    manager = plugin_manager()
    while True:
        try:
            register(manager, loaded)
            parser, commands, run = _base_parser(infos)
            call_hook(manager, "sinewy_cli_commands", subparsers=commands)
            call_hook(manager, "sinewy_run_options", parser=run)
            return parser
        except PluginLoadError as exc:  # leave the plugin out and build the parser again
            info = next((i for i in infos if i.name == exc.plugin and i.plugin), None)
            if info is None:
                raise
            loaded.remove(info.plugin)
            info.plugin, info.error = None, exc


def _base_parser(
    infos: list[PluginInfo],
) -> tuple[argparse.ArgumentParser, argparse._SubParsersAction, argparse.ArgumentParser]:
    parser = argparse.ArgumentParser(prog="sinewy", description="the sinewy game engine")
    commands = parser.add_subparsers(title="commands", metavar="COMMAND")
    listing = commands.add_parser("plugins", help="list the installed plugins and their status")
    listing.set_defaults(func=functools.partial(plugins_command, infos))
    run = commands.add_parser("run", help="run a game (a .py module or a game folder)")
    _run_arguments(run)
    run.set_defaults(func=functools.partial(run_command, infos, run))
    try:
        from sinewy.core.assets.cli import add_asset_command
    except ModuleNotFoundError as exc:
        if not (exc.name or "").startswith("sinewy.core.assets"):
            raise
    else:
        add_asset_command(commands)
    return parser, commands, run


def _run_arguments(run: argparse.ArgumentParser) -> None:
    run.add_argument("path", metavar="PATH", help="game module (.py) or folder")
    run.add_argument("--headless", action="store_true", help="no window, fixed clock")
    run.add_argument("--frames", type=_frame_count, metavar="N", help="stop after N frames")
    run.add_argument(
        "--plugins", metavar="NAMES",
        help="comma-separated plugins to use (with what they require) instead of all installed",
    )
    run.add_argument(
        "--list-systems", action="store_true",
        help="print every stage's systems in run order, with their plugins, instead of running",
    )
    run.add_argument(
        "--watch", action="store_true",
        help="reload assets, textures, shaders, fonts, sounds and action maps changed on disk",
    )


def plugins_command(infos: list[PluginInfo], options: argparse.Namespace) -> int:
    """Print one row per installed plugin; exit status 1 when any is not ok."""
    rows = [("NAME", "VERSION", "DISTRIBUTION", "REQUIRES", "STATUS")]
    for info in infos:
        requirements = info.plugin.requirements if info.plugin else []
        rows.append((
            info.name,
            info.version,
            info.distribution,
            ",".join(r.name for r in requirements) or "-",
            _status(info, infos),
        ))
    print("\n".join(_columns(rows)))
    return 0 if all(row[-1] == "ok" for row in rows[1:]) else 1


def run_command(
    infos: list[PluginInfo], run: argparse.ArgumentParser, options: argparse.Namespace
) -> int:
    """``sinewy run``: load the game, make the App, run it (or list its systems)."""
    path = Path(options.path)
    if not path.exists():
        raise GameError(f"{path}: no such file or folder")
    folder = path.resolve() if path.is_dir() else path.resolve().parent
    app = App(plugins=_select(infos, options.plugins), headless=options.headless,
              game_dir=folder)
    if options.watch:
        app.insert_resource(Watcher())
        app.add_system(poll_watched, Stage.INPUT, order=Order.FIRST)
    with app.use_world():
        setup = call_hook(app.plugin_manager, "sinewy_load_game", path=path) or load_game(path)
        with app.adding_systems_for("game"):
            try:
                setup(app)
            except (OSError, AssetFormatError, UserFileError) as exc:  # a file it loads: one line
                raise GameError(f"{path}: {exc}") from exc
        app.build()
        _refuse_options_of_others(app, run, options, infos)
        call_hook(app.plugin_manager, "sinewy_configure", app=app, options=options)
    if options.list_systems:
        print(format_systems(app))
        return 0
    try:
        app.run(frames=options.frames)
    except (UserFileError, MissingFileError) as exc:  # a file a system loads: one line
        raise GameError(str(exc)) from exc
    if app.stop_signal is not None:  # stopped cleanly at a frame boundary: say so, as a shell does
        print(f"sinewy run: stopped by {signal.Signals(app.stop_signal).name} after "
              f"{app.time.frame} frames (shut down cleanly)", file=sys.stderr)
        return 128 + app.stop_signal
    return 0


def format_systems(app: App) -> str:
    """Every stage (then every state schedule) with its systems in run order: order label,
    plugin ("-" for systems added outside a plugin's build), system, run condition."""
    entries = app.system_entries()
    schedules = [*Stage, *(s for s in entries if not isinstance(s, Stage))]
    rows = {
        schedule: [
            ("  " + entry.order.name, entry.plugin or "-", _display(entry.name),
             f"run_if={entry.run_if!r}" if entry.run_if is not None else "")
            for entry in entries.get(schedule, ())
        ]
        for schedule in schedules
    }
    table = iter(_columns([row for stage_rows in rows.values() for row in stage_rows]))
    lines = []
    for schedule in schedules:
        lines.append(schedule.name if isinstance(schedule, Stage) else str(schedule))
        lines += [next(table) for _ in rows[schedule]] or ["  (no systems)"]
    return "\n".join(lines)


def _display(name: str) -> str:
    return name[len(_GAME_PREFIX):] if name.startswith(_GAME_PREFIX) else name


def _columns(rows: Sequence[Sequence[str]]) -> list[str]:
    """Rows as lines of left-aligned columns (the last one unpadded)."""
    if not rows:
        return []
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]) - 1)]
    return [
        ("  ".join(c.ljust(w) for c, w in zip(row, widths, strict=False)) + "  " + row[-1])
        .rstrip() for row in rows
    ]


def _refuse_options_of_others(
    app: App, run: argparse.ArgumentParser, options: argparse.Namespace, infos: list[PluginInfo]
) -> None:
    """An option given to ``sinewy run`` that belongs to an installed plugin this run leaves out
    (``--record`` with ``--plugins core``) is an error naming the plugin, not silently ignored."""
    accepted = _run_dests(app.plugin_manager)
    in_app = {plugin.name for plugin in app.plugins}
    for dest, value in vars(options).items():
        if dest in accepted or value == run.get_default(dest):
            continue
        option = "--" + dest.replace("_", "-")
        owner = next((info for info in infos if info.plugin is not None
                      and info.name not in in_app and dest in _run_dests(info.plugin)), None)
        whose = (f"an option of plugin {owner.name!r} ({owner.distribution})" if owner
                 else "an option of a plugin")
        raise PluginError(
            f"{option} is {whose}, which this run does not use (plugins: "
            f"{', '.join(sorted(in_app))}): add it to --plugins, or leave {option} out"
        )


def _run_dests(plugins: Any) -> set[str]:
    """The ``sinewy run`` option names (dests) of a plugin manager's plugins, or of one plugin."""
    if isinstance(plugins, Plugin):
        manager = plugin_manager()
        register(manager, [plugins])
    else:
        manager = plugins
    scratch = argparse.ArgumentParser(add_help=False)
    _run_arguments(scratch)
    call_hook(manager, "sinewy_run_options", parser=scratch)
    return {*vars(scratch.parse_known_args(["-"])[0]), "func"}


def load_game(path: Path) -> GameSetup:
    """``setup(app)`` of the game module or folder at ``path`` (see the module docstring)."""
    module = _import_game(path)
    setup = getattr(module, "setup", None)
    game_plugin = getattr(module, "GamePlugin", None)
    if game_plugin is not None and not (
        isinstance(game_plugin, type) and issubclass(game_plugin, Plugin)
    ):
        raise GameError(
            f"{module.__file__}: GamePlugin must be a sinewy.core.plugin.Plugin subclass"
        )
    if game_plugin is not None and not _accepts(game_plugin):
        raise GameError(f"{module.__file__}: GamePlugin() must be constructible without arguments")
    if setup is not None and not (callable(setup) and _accepts(setup, None)):
        raise GameError(f"{module.__file__}: setup must be a function setup(app)")
    if setup is None and game_plugin is None:
        raise GameError(f"{module.__file__}: defines neither setup(app) nor a GamePlugin class")

    def set_up(app: App) -> None:
        if game_plugin is not None:
            app.add_plugin(game_plugin)
        if setup is not None:
            setup(app)

    return set_up


def _accepts(function: Callable[..., Any], *args: Any) -> bool:
    """Whether ``function(*args)`` fits its signature (True when it has none to inspect)."""
    try:
        inspect.signature(function).bind(*args)
    except TypeError:
        return False
    except ValueError:  # no signature (some builtins)
        return True
    return True


def _import_game(path: Path) -> ModuleType:
    path = path.resolve()
    if path.is_dir():
        file = next((path / n for n in ("game.py", "__main__.py") if (path / n).is_file()), None)
        if file is None:
            raise GameError(f"{path}: a game folder needs a game.py or __main__.py")
        package = _game_package(path)
        name = f"{package}.{file.stem}"
    elif path.suffix == ".py":
        file, name = path, _module_name(path.stem)
    else:
        raise GameError(f"{path}: expected a .py module or a game folder")
    if str(file.parent) not in sys.path:
        sys.path.insert(0, str(file.parent))  # sibling imports work as when run as a script
    spec = importlib.util.spec_from_file_location(name, file)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except Exception as exc:
        del sys.modules[name]
        raise GameError(f"{file}: {_import_failure(exc)}") from exc
    return module


def _game_package(folder: Path) -> str:
    """Make the folder an importable package under a private name; returns the name."""
    name = _module_name(folder.name)
    init = folder / "__init__.py"
    if init.is_file():
        spec = importlib.util.spec_from_file_location(
            name, init, submodule_search_locations=[str(folder)]
        )
    else:
        spec = importlib.machinery.ModuleSpec(name, None, is_package=True)
        spec.submodule_search_locations = [str(folder)]
    assert spec is not None
    package = importlib.util.module_from_spec(spec)
    sys.modules[name] = package
    if spec.loader is not None:
        try:
            spec.loader.exec_module(package)
        except Exception as exc:
            del sys.modules[name]
            raise GameError(f"{init}: {_import_failure(exc)}") from exc
    return name


def _module_name(stem: str) -> str:
    return _GAME_PREFIX + re.sub(r"\W", "_", stem)


def _import_failure(exc: BaseException) -> str:
    """Why a game failed to import, with where: a sinewy plugin package that is not installed
    says which distribution to pip install."""
    name = exc.name if isinstance(exc, ModuleNotFoundError) else None
    parts = (name or "").split(".")
    if len(parts) >= 2 and parts[0] == "sinewy":
        package = ".".join(parts[:2])
        if importlib.util.find_spec(package) is None:
            return (f"imports {package}, which is not installed: pip install sinewy-{parts[1]} "
                    f"({_where(exc)})")
    return f"failed to import: {_one_line(exc)} ({_where(exc)})"


def _one_line(exc: BaseException) -> str:
    if isinstance(exc, SyntaxError):
        return f"{type(exc).__name__}: {exc.msg}"
    return f"{type(exc).__name__}: {exc}"


def _where(exc: BaseException) -> str:
    if isinstance(exc, SyntaxError):  # in the game file or a module it imports
        where = f"{Path(exc.filename).name}:" if exc.filename else "line "
        return f"{where}{exc.lineno}"
    frame = traceback.extract_tb(exc.__traceback__)[-1]
    return f"{Path(frame.filename).name}:{frame.lineno}"


def _select(infos: list[PluginInfo], names: str | None) -> list[Plugin]:
    by_name = {info.name: info for info in infos}
    if names is None:
        chosen = list(by_name)
    else:
        chosen, todo = [], [n.strip() for n in names.split(",") if n.strip()]
        while todo:
            name = todo.pop(0)
            if name in chosen:
                continue
            if name not in by_name:
                raise PluginError(
                    f"--plugins: no installed plugin {name!r} (installed: {', '.join(by_name)})"
                )
            chosen.append(name)
            plugin = by_name[name].plugin
            todo += [r.name for r in plugin.requirements if r.name in by_name] if plugin else []
    plugins = []
    for name in chosen:
        info = by_name[name]
        if info.error is not None:
            raise info.error
        assert info.plugin is not None
        plugins.append(info.plugin)
    return plugins


def _status(info: PluginInfo, infos: list[PluginInfo]) -> str:
    loaded = {i.name for i in infos if i.error is None}
    if info.error is not None:
        return f"failed to load: {info.error.reason}"
    assert info.plugin is not None
    installed = {i.name for i in infos}
    missing = [
        f"{r.name} (failed to load)" if r.name in installed else
        f"{r.name} (pip install {r.distribution})"
        for r in info.plugin.requirements if r.name not in loaded
    ]
    return "missing requirement: " + ", ".join(missing) if missing else "ok"


def _frame_count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected frames >= 0, got {value}")
    return value
