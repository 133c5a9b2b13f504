"""The input plugin: reads this frame's events from one source into the ``InputState`` and
``Actions`` resources in ``Stage.INPUT``.

The source, chosen at the first frame: the one given to the plugin; a script
(``--input-script``); a replay (``--replay-input``, which also runs the recorded frame times and
stops the App after the recorded frames); else the live glfw window of the ``Window`` resource,
when it has a handle. ``--record-input FILE`` records whatever the source delivers, written
atomically at shutdown. The plugin's ``actions`` are bound at build; bindings from
``--input-actions`` at the first frame, so they override a game's defaults bound in STARTUP.
Files are read and checked at build and at configure, so that bad input fails before the first
frame.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Iterable, Mapping
from dataclasses import replace
from pathlib import Path

from sinewy.core.app import App, Order, Stage, Window
from sinewy.core.errors import SinewyError
from sinewy.core.plugin import Plugin, hookimpl
from sinewy.core.watch import watch_file
from sinewy.input.actions import ActionMap, Actions, load_action_map, parse_action_map
from sinewy.input.recording import InputLog, read_input_file
from sinewy.input.replay import ReplayClock
from sinewy.input.sources import GlfwSource, InputSource, RecordingSource, ScriptedSource
from sinewy.input.state import InputState

PathLike = str | os.PathLike[str]


class InputConfigError(SinewyError, ValueError):
    """Input options that do not fit together or do not fit the App."""


QUIT = "quit"  # the action that ends a run
QUIT_KEYS = ("escape",)  # its binding where neither the game nor an action file gives one


class InputPlugin(Plugin):
    """Keyboard, mouse and gamepad input for an App.

    ``source``: where events come from (default: chosen at the first frame, see the module doc);
    ``actions``: initial action map, a mapping ``{action: [controls]}`` or a TOML/JSON file;
    ``script`` / ``replay``: an input file to play (a replay also replays the frame times and
    stops the App when it ends, unless ``exit_after_replay=False``); ``record``: a file to record
    the session to. The action ``quit`` (bound to ``escape`` unless the game or an action file
    binds it otherwise) stops the App at the end of the frame it is pressed in, windowed or
    not; ``quit_on=None`` turns that off for a game that uses escape itself.
    """

    name = "input"
    distribution = "sinewy-input"

    def __init__(
        self,
        source: InputSource | None = None,
        *,
        actions: Mapping[str, Iterable[str]] | PathLike | None = None,
        script: PathLike | None = None,
        replay: PathLike | None = None,
        record: PathLike | None = None,
        exit_after_replay: bool = True,
        quit_on: str | None = QUIT,
    ) -> None:
        self.source = source
        self.actions = actions
        self.actions_file: PathLike | None = None
        """Bindings from ``--input-actions``: override those of ``actions``."""
        self.script = script
        self.replay = replay
        self.record = record
        self.exit_after_replay = exit_after_replay
        self.quit_on = quit_on
        self._bindings = ActionMap()
        self._file_bindings = ActionMap()
        self._log: InputLog | None = None
        self._active: InputSource | None = None
        self._first_frame = True
        self._replay_frames: int | None = None

    def use_source(self, source: InputSource, *, fallback: bool = False) -> bool:
        """Read the events from ``source`` (call it before the first frame, such as in
        ``setup`` or a STARTUP system). ``fallback=True`` uses it only where no source, script
        or replay was given (by the game or the command line); returns whether it is used."""
        if not self._first_frame:
            raise InputConfigError("input: use_source after the first frame; call it in setup "
                                   "or a STARTUP system")
        given = [n for n in ("source", "script", "replay") if getattr(self, n) is not None]
        if fallback and given:
            return False
        if given and given != ["source"]:
            raise InputConfigError(f"input: use_source while {given[0]} is given; give one")
        self.source = source
        return True

    # hooks

    @hookimpl
    def sinewy_run_options(self, parser: argparse.ArgumentParser) -> None:
        group = parser.add_argument_group("input")
        play = group.add_mutually_exclusive_group()
        play.add_argument(
            "--input-script", metavar="FILE", help="play the timed input events of FILE"
        )
        play.add_argument(
            "--replay-input",
            metavar="FILE",
            help="replay a session recorded with --record-input (frame for frame, then exit)",
        )
        group.add_argument(
            "--record-input", metavar="FILE", help="record the input of this session to FILE"
        )
        group.add_argument(
            "--input-actions", metavar="FILE", help="action bindings from a TOML or JSON file"
        )

    @hookimpl
    def sinewy_configure(self, app: App, options: argparse.Namespace) -> None:
        for option, attr in (
            ("input_script", "script"),
            ("replay_input", "replay"),
            ("record_input", "record"),
            ("input_actions", "actions_file"),
        ):
            value = getattr(options, option, None)
            if value is not None:
                setattr(self, attr, value)
        self._prepare(app)

    @hookimpl
    def sinewy_build(self, app: App) -> None:
        self._prepare(app)
        state = InputState(step_count=lambda: app.time.step)
        app.insert_resource(state)
        bindings = self._bindings
        if self.quit_on is not None and self.quit_on not in bindings.actions:
            bindings = replace(bindings, actions={**bindings.actions, self.quit_on: QUIT_KEYS})
        actions = Actions(state, bindings)
        app.insert_resource(actions)
        if self.actions is not None and not isinstance(self.actions, Mapping):
            watch_file(app, self.actions, lambda path: actions.update(load_action_map(path)),
                       what="action map")
        app.add_system(self._read_input, Stage.INPUT, order=Order.FIRST)
        app.add_system(self._close_source, Stage.SHUTDOWN)

    @hookimpl
    def sinewy_shutdown(self, app: App) -> None:
        # Normally the SHUTDOWN system closed the source; when an earlier SHUTDOWN system raised
        # it did not run, and the window may be gone by now: keep only the recording.
        if isinstance(self._active, RecordingSource):
            self._active.save()
        self._active = None

    # systems

    def _read_input(self, app: App) -> None:
        if self._first_frame:
            self._first_frame = False
            app.resource(Actions).rebind_declared(self._file_bindings, str(self.actions_file))
            if self.actions_file is not None:
                watch_file(app, self.actions_file, lambda path: app.resource(
                    Actions).rebind_declared(load_action_map(path), str(path)),
                    what="action map")
            self._active = self._choose_source(app)
        state = app.resource(InputState)
        state.begin_frame()
        if self._active is not None:
            for event in self._active.poll(state.frame):
                state.apply(event)
        if self._replay_frames is not None and state.frame >= self._replay_frames - 1:
            app.exit()
        actions = app.resource(Actions)
        if self.quit_on in actions.names and actions.pressed(self.quit_on):
            app.exit()

    def _close_source(self, app: App) -> None:
        active, self._active = self._active, None
        if active is not None:
            active.close()

    # options

    def _prepare(self, app: App) -> None:
        """Check the options and read the files they name (at build and at configure, whichever
        comes last sees the final options), so that bad input fails before the first frame."""
        chosen = [n for n in ("source", "script", "replay") if getattr(self, n) is not None]
        if len(chosen) > 1:
            raise InputConfigError(f"input: give one of source, script, replay; got {chosen}")
        if self.record is not None:
            _check_record_target(Path(self.record))
        if isinstance(self.actions, Mapping):
            self._bindings = ActionMap(parse_action_map(self.actions, "InputPlugin(actions=...)"))
        elif self.actions is not None:
            self._bindings = load_action_map(self.actions)
        if self.actions_file is not None:
            self._file_bindings = load_action_map(self.actions_file)
        if self.script is not None:
            self._log = read_input_file(self.script)
        if self.replay is not None:
            log = read_input_file(self.replay)
            if log.fixed_dt is not None and log.fixed_dt != app.time.fixed_dt:
                raise InputConfigError(
                    f"{self.replay}: recorded with fixed_dt {log.fixed_dt!r} s but the App runs "
                    f"with {app.time.fixed_dt!r} s; run it with --fixed-dt {log.fixed_dt!r}"
                )
            if log.frames is None and self.exit_after_replay:
                raise InputConfigError(
                    f"{self.replay}: a replay stops after the frames its header counts, and this "
                    "header has no 'frames' (recordings have it); play a script with "
                    "--input-script (and --frames N)"
                )
            if log.frame_dts:
                app.clock = ReplayClock(log.frame_dts, app.time.fixed_dt)
            self._replay_frames = log.frames if self.exit_after_replay else None
            self._log = log

    def _choose_source(self, app: App) -> InputSource | None:
        source = self.source
        if source is None and self._log is not None:
            source = ScriptedSource(self._log.events, frames=self._log.frames)
        if source is None and app.has_resource(Window):
            handle = app.resource(Window).handle
            if handle is not None:
                source = GlfwSource(handle)
        if self.record is not None:
            source = RecordingSource(
                source or ScriptedSource([]),
                self.record,
                fixed_dt=app.time.fixed_dt,
                frame_dt=lambda: app.time.dt,
            )
        return source


def _check_record_target(path: Path) -> None:
    """Refuse a recording target that cannot be written, before the session is played."""
    folder = path.parent
    if path.is_dir():
        problem = "it is a folder; expected a file name"
    elif folder.exists() and not folder.is_dir():
        problem = f"{folder} is not a folder"
    elif not folder.exists():
        problem = f"folder {folder} does not exist"
    else:
        return
    raise InputConfigError(f"{path}: cannot record input there: {problem}")
