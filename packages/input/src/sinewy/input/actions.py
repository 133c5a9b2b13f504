"""Action maps: named actions bound to keys, mouse and pad buttons, and axis actions bound to
gamepad axes (the :class:`Actions` resource).

An action is held while any of its bindings is held. It is *pressed* in the frame in which it
becomes held (a second binding going down while the first is still held is no new press) and
*released* in the frame in which its last held binding goes up.

The game declares its actions (``InputPlugin(actions=...)``, or ``bind`` in a STARTUP system);
a file (TOML or JSON, chosen by the suffix) only rebinds them: ``Actions.load`` and
``--input-actions`` refuse an action the game has not declared, naming the nearest declared
ones, so a misspelt ``lefft`` is an error instead of a new action nothing reads. A file holds
one table ``actions`` mapping each action to a control name or a list of them::

    [actions]
    fire = ["space", "mouse_left", "pad_a"]
    left = ["a", "left", "pad_left_x-"]

and optionally ``axes`` (an axis action: one gamepad axis, or two as x and y) and ``gamepad``
(:class:`~sinewy.input.gamepad.GamepadSettings`)::

    [axes]
    move = ["pad_left_x", "pad_left_y"]

    [gamepad]
    dead_zone = 0.2

Files are at most ``MAX_FILE_BYTES``; errors name the file (and the line where the parser
knows it, or where nesting or a number goes past what can be read) and echo briefly.
"""

from __future__ import annotations

import difflib
import json
import os
import reprlib
import tomllib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from sinewy.core.errors import SinewyError
from sinewy.core.paths import UserFileError
from sinewy.input.gamepad import GamepadSettingError, check_settings
from sinewy.input.keys import UnknownControlError, axis_name, control_name
from sinewy.input.state import InputState


class UnknownActionError(SinewyError, LookupError):
    """A query or change for an action that has not been defined."""


class ActionMapError(UserFileError):
    """An action map (file or mapping) that is not valid: names the file, action and bad key."""


#: Largest action map file, in bytes.
MAX_FILE_BYTES = 256 << 10
TABLES = ("actions", "axes", "gamepad")


@dataclass(frozen=True)
class ActionMap:
    """What an action file gives: button ``actions``, axis actions ``axes`` (one axis, or x and
    y) and the ``gamepad`` settings it sets (the others keep theirs)."""

    actions: dict[str, tuple[str, ...]] = field(default_factory=dict)
    axes: dict[str, tuple[str, ...]] = field(default_factory=dict)
    gamepad: dict[str, object] = field(default_factory=dict)


class Actions:
    """Named actions over an :class:`InputState`; rebindable at run time."""

    def __init__(
        self, state: InputState, bindings: Mapping[str, Iterable[str]] | ActionMap | None = None
    ) -> None:
        self.state = state
        self._bindings: dict[str, tuple[str, ...]] = {}
        self._axes: dict[str, tuple[str, ...]] = {}
        if bindings is not None:
            self.update(bindings)

    # -- the map

    @property
    def names(self) -> tuple[str, ...]:
        """Every defined action, in definition order."""
        return tuple(self._bindings)

    def bindings(self, action: str) -> tuple[str, ...]:
        """The controls bound to ``action``."""
        return self._lookup(action)

    def bind(self, action: str, *controls: str) -> None:
        """Add ``controls`` to ``action`` (defining it if new)."""
        new = _controls(controls, f"action {action!r}")
        current = self._bindings.get(action, ())
        self._bindings[action] = current + tuple(c for c in dict.fromkeys(new) if c not in current)

    def rebind(self, action: str, *controls: str) -> None:
        """Replace the bindings of ``action`` with ``controls`` (none leaves it unbound)."""
        self._bindings[action] = tuple(dict.fromkeys(_controls(controls, f"action {action!r}")))

    def unbind(self, action: str, *controls: str) -> None:
        """Remove ``controls`` from ``action``; with no controls, remove all its bindings."""
        current = self._lookup(action)
        drop = set(_controls(controls, f"action {action!r}")) if controls else set(current)
        self._bindings[action] = tuple(c for c in current if c not in drop)

    def remove(self, action: str) -> None:
        """Forget ``action`` altogether."""
        self._lookup(action)
        del self._bindings[action]

    def update(self, bindings: Mapping[str, Iterable[str]] | ActionMap) -> None:
        """Rebind (or define) every action named in ``bindings``, a mapping of button actions or
        a whole :class:`ActionMap`; others keep theirs."""
        if not isinstance(bindings, ActionMap):
            bindings = ActionMap(parse_action_map(bindings, "bindings"))
        self._bindings.update(bindings.actions)
        self._axes.update(bindings.axes)
        if bindings.gamepad:
            self.state.configure_gamepad(replace(self.state.gamepad, **bindings.gamepad))

    def load(self, path: str | os.PathLike[str]) -> None:
        """Rebind the declared actions named in the TOML or JSON file at ``path``."""
        self.rebind_declared(load_action_map(path), str(path))

    def rebind_declared(self, bindings: ActionMap, source: str) -> None:
        """Rebind the actions of a parsed action map from ``source`` (a file: it starts the
        error). Each must be declared already; else ``ActionMapError`` with the nearest names."""
        for kind, given, declared in (("action", bindings.actions, self._bindings),
                                      ("axis action", bindings.axes, self._axes)):
            for action in given:
                if action not in declared:
                    near = difflib.get_close_matches(action, list(declared), n=3) \
                        if len(action) <= 64 else []
                    hint = f"; did you mean {' or '.join(map(repr, near))}?" if near else ""
                    raise ActionMapError(
                        f"{source}: unknown {kind} {reprlib.repr(action)}{hint} (the game "
                        f"declares {_names(declared)}; an action file only rebinds those)"
                    )
        self.update(bindings)

    # -- axis actions

    @property
    def axis_names(self) -> tuple[str, ...]:
        """Every defined axis action, in definition order."""
        return tuple(self._axes)

    def axis_bindings(self, action: str) -> tuple[str, ...]:
        """The axes bound to axis action ``action``: one, or x and y."""
        return self._axis_lookup(action)

    def bind_axis(self, action: str, *axes: str) -> None:
        """Bind axis action ``action`` to one gamepad axis (:meth:`value`) or to two, x and y
        (:meth:`vector`), replacing its axes: ``bind_axis("move", "pad_left_x", "pad_left_y")``."""
        self._axes[action] = _axes(list(axes), f"axis action {reprlib.repr(action)}")

    def value(self, action: str) -> float:
        """A one-axis action's value, dead zone applied: -1 .. 1 for a stick, 0 .. 1 for a
        trigger."""
        axes = self._axis_lookup(action)
        if len(axes) != 1:
            raise UnknownActionError(f"{action!r} is a two-axis action: read it with vector()")
        return self.state.axis(axes[0])

    def vector(self, action: str) -> tuple[float, float]:
        """A two-axis action's (x, y), each axis as :meth:`InputState.axis` reads it (a stick's
        pair with its radial dead zone)."""
        axes = self._axis_lookup(action)
        if len(axes) != 2:
            raise UnknownActionError(f"{action!r} is a one-axis action: read it with value()")
        return self.state.axis(axes[0]), self.state.axis(axes[1])

    # -- queries

    def held(self, action: str) -> bool:
        """True while any binding of ``action`` is held."""
        return any(self.state.held(c) for c in self._lookup(action))

    def pressed(self, action: str) -> bool:
        """True in the frame in which ``action`` went from not held to held (or was tapped)."""
        controls = self._lookup(action)
        return any(self.state.pressed(c) for c in controls) and not any(
            self.state.held_before(c) for c in controls
        )

    def released(self, action: str) -> bool:
        """True in the frame in which the last held binding of ``action`` went up."""
        controls = self._lookup(action)
        return any(self.state.released(c) for c in controls) and not any(
            self.state.held(c) for c in controls
        )

    def step_pressed(self, action: str) -> bool:
        """For UPDATE systems: ``pressed``, true in exactly one fixed step (see ``InputState``)."""
        controls = self._lookup(action)
        return any(self.state.step_pressed(c) for c in controls) and not any(
            self.state.held_before_step(c) for c in controls
        )

    def step_released(self, action: str) -> bool:
        """For UPDATE systems: ``released``, true in exactly one fixed step."""
        controls = self._lookup(action)
        return any(self.state.step_released(c) for c in controls) and not any(
            self.state.held(c) for c in controls
        )

    def axis(self, negative: str, positive: str) -> float:
        """-1.0, 0.0 or 1.0 from two actions held (both or neither give 0.0)."""
        return float(self.held(positive)) - float(self.held(negative))

    def _axis_lookup(self, action: str) -> tuple[str, ...]:
        try:
            return self._axes[action]
        except KeyError:
            raise UnknownActionError(
                f"unknown axis action {reprlib.repr(action)} (defined: {_names(self._axes)})"
            ) from None

    def _lookup(self, action: str) -> tuple[str, ...]:
        try:
            return self._bindings[action]
        except KeyError:
            raise UnknownActionError(
                f"unknown action {reprlib.repr(action)} (defined: {_names(self._bindings)})"
            ) from None


def _names(actions: Iterable[str], most: int = 20) -> str:
    names = list(actions)
    listed = ", ".join(reprlib.repr(a) for a in names[:most])
    return (listed + (f", ... ({len(names)} in all)" if len(names) > most else "")) or "none"


def _controls(controls: Iterable[str], where: str) -> list[str]:
    try:
        return [control_name(c) for c in controls]
    except UnknownControlError as exc:
        raise ActionMapError(f"{where}: {exc}") from None


def parse_action_map(data: object, source: str) -> dict[str, tuple[str, ...]]:
    """Validate an action map ``{action: control or [controls]}``; ``source`` starts errors."""
    if not isinstance(data, Mapping):
        raise ActionMapError(f"{source}: expected a table of actions, got {type(data).__name__}")
    parsed: dict[str, tuple[str, ...]] = {}
    for action, value in data.items():
        if not isinstance(action, str) or not action:
            raise ActionMapError(
                f"{source}: action names must be non-empty strings, got {reprlib.repr(action)}"
            )
        where = f"{source}: action {reprlib.repr(action)}"
        controls = [value] if isinstance(value, str) else value
        if not isinstance(controls, list | tuple) or not all(isinstance(c, str) for c in controls):
            raise ActionMapError(
                f"{where}: expected a key name or a list of key names, got {reprlib.repr(value)}"
            )
        parsed[action] = tuple(dict.fromkeys(_controls(controls, where)))
    return parsed


def _axes(axes: object, where: str) -> tuple[str, ...]:
    named = [axes] if isinstance(axes, str) else axes
    if not (isinstance(named, list | tuple) and 1 <= len(named) <= 2):
        raise ActionMapError(
            f"{where}: expected a gamepad axis or a list of two (x, y) such as "
            f"['pad_left_x', 'pad_left_y'], got {reprlib.repr(axes)}"
        )
    try:
        return tuple(axis_name(axis) for axis in named)
    except UnknownControlError as exc:
        raise ActionMapError(f"{where}: {exc}") from None


def parse_axis_map(data: object, source: str) -> dict[str, tuple[str, ...]]:
    """Validate an axis map ``{action: axis or [x axis, y axis]}``; ``source`` starts errors."""
    if not isinstance(data, Mapping):
        raise ActionMapError(f"{source}: [axes]: expected a table of axis actions, got "
                             f"{type(data).__name__}")
    parsed = {}
    for action, value in data.items():
        if not isinstance(action, str) or not action:
            raise ActionMapError(f"{source}: [axes]: axis action names must be non-empty "
                                 f"strings, got {reprlib.repr(action)}")
        parsed[action] = _axes(value, f"{source}: [axes] {reprlib.repr(action)}")
    return parsed


def parse_gamepad(data: object, source: str) -> dict[str, object]:
    """Validate a ``[gamepad]`` table of settings; ``source`` starts errors."""
    try:
        return check_settings(data)
    except GamepadSettingError as exc:
        raise ActionMapError(f"{source}: [gamepad] {exc}") from None


def load_action_map(path: str | os.PathLike[str]) -> ActionMap:
    """Read an action map from a ``.toml`` or ``.json`` file (its ``actions``, ``axes`` and
    ``gamepad`` tables)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".toml", ".json"):
        raise ActionMapError(
            f"{path}: action maps are .toml or .json files, not {reprlib.repr(suffix)}"
        )
    try:
        with path.open("rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ActionMapError(f"{path}: cannot read action map: {exc.strerror or exc}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ActionMapError(f"{path}: larger than {MAX_FILE_BYTES} bytes; an action map is a "
                             "short table")
    try:
        text = raw.decode("utf-8").removeprefix("\ufeff")  # editors may start with a BOM
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise ActionMapError(f"{path}:{line}: not UTF-8 text") from None
    data = _parse(path, text, tomllib.loads if suffix == ".toml" else _JSON.decode)
    if not isinstance(data, dict) or not set(data) & set(TABLES):
        raise ActionMapError(f"{path}: expected a top-level table 'actions' mapping names to keys"
                             " (or 'axes', 'gamepad')")
    extra = sorted(set(data) - set(TABLES))
    if extra:
        raise ActionMapError(
            f"{path}: unknown top-level keys {reprlib.repr(extra)} (the tables read are "
            "'actions', 'axes' and 'gamepad')"
        )
    return ActionMap(
        parse_action_map(data.get("actions", {}), str(path)),
        parse_axis_map(data.get("axes", {}), str(path)),
        parse_gamepad(data.get("gamepad", {}), str(path)),
    )


def _parse(path: Path, text: str, parse: Callable[[str], Any]) -> Any:
    """``parse(text)``; every failure an ``ActionMapError`` naming the file and the line."""
    kind = "TOML" if parse is tomllib.loads else "JSON"
    try:
        return parse(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        raise ActionMapError(f"{path}: not valid {kind}: {exc}") from None
    except (RecursionError, ValueError) as exc:  # the parser gives no position: find the line
        line = _first_failing_line(text, parse, type(exc))
        what = "nested too deeply" if isinstance(exc, RecursionError) else \
            "holds an integer too long to read"
        raise ActionMapError(f"{path}:{line}: not valid {kind}: {what}") from None


def _first_failing_line(text: str, parse: Callable[[str], Any], error: type) -> int:
    """The first line whose prefix of the file fails to parse with ``error`` (bisection)."""
    lines = text.splitlines(keepends=True)
    low, high = 1, len(lines)
    while low < high:
        middle = (low + high) // 2
        try:
            parse("".join(lines[:middle]))
            fails = False
        except (tomllib.TOMLDecodeError, json.JSONDecodeError):
            fails = False  # an unfinished prefix
        except (RecursionError, ValueError) as exc:
            fails = isinstance(exc, error)
        if fails:
            high = middle
        else:
            low = middle + 1
    return low


def _integer(text: str) -> int:
    if len(text.lstrip("-")) > 18:
        raise ValueError("integer too long")
    return int(text)


_JSON = json.JSONDecoder(parse_int=_integer)
