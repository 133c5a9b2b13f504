"""Action maps: named actions bound to keys and mouse buttons (the :class:`Actions` resource).

An action is held while any of its bindings is held. It is *pressed* in the frame in which it
becomes held (a second binding going down while the first is still held is no new press) and
*released* in the frame in which its last held binding goes up.

Files (TOML or JSON, chosen by the suffix) hold one table ``actions`` mapping each action to a
control name or a list of them::

    [actions]
    fire = ["space", "mouse_left"]
    left = ["a", "left"]
"""

from __future__ import annotations

import json
import os
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path

from sinewy.input.keys import UnknownControlError, control_name
from sinewy.input.state import InputState


class UnknownActionError(LookupError):
    """A query or change for an action that has not been defined."""


class ActionMapError(ValueError):
    """An action map (file or mapping) that is not valid: names the file, action and bad key."""


class Actions:
    """Named actions over an :class:`InputState`; rebindable at run time."""

    def __init__(
        self, state: InputState, bindings: Mapping[str, Iterable[str]] | None = None
    ) -> None:
        self.state = state
        self._bindings: dict[str, tuple[str, ...]] = {}
        if bindings is not None:
            self.update(parse_action_map(bindings, "bindings"))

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

    def update(self, bindings: Mapping[str, Iterable[str]]) -> None:
        """Rebind every action named in ``bindings`` (others keep theirs)."""
        parsed = parse_action_map(bindings, "bindings")
        for action, controls in parsed.items():
            self._bindings[action] = controls

    def load(self, path: str | os.PathLike[str]) -> None:
        """Rebind the actions named in the TOML or JSON file at ``path``."""
        self.update(load_action_map(path))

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

    def _lookup(self, action: str) -> tuple[str, ...]:
        try:
            return self._bindings[action]
        except KeyError:
            known = ", ".join(repr(a) for a in self._bindings) or "none"
            raise UnknownActionError(f"unknown action {action!r} (defined: {known})") from None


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
                f"{source}: action names must be non-empty strings, got {action!r}"
            )
        controls = [value] if isinstance(value, str) else value
        if not isinstance(controls, list | tuple) or not all(isinstance(c, str) for c in controls):
            raise ActionMapError(
                f"{source}: action {action!r}: expected a key name or a list of key names, "
                f"got {value!r}"
            )
        parsed[action] = tuple(dict.fromkeys(_controls(controls, f"{source}: action {action!r}")))
    return parsed


def load_action_map(path: str | os.PathLike[str]) -> dict[str, tuple[str, ...]]:
    """Read an action map from a ``.toml`` or ``.json`` file (its ``actions`` table)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".toml", ".json"):
        raise ActionMapError(f"{path}: action maps are .toml or .json files, not {suffix!r}")
    try:
        if suffix == ".toml":
            with path.open("rb") as f:
                data = tomllib.load(f)
        else:
            data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ActionMapError(f"{path}: cannot read action map: {exc}") from None
    except (tomllib.TOMLDecodeError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ActionMapError(f"{path}: not valid {suffix[1:].upper()}: {exc}") from None
    if not isinstance(data, dict) or "actions" not in data:
        raise ActionMapError(f"{path}: expected a top-level table 'actions' mapping names to keys")
    extra = sorted(set(data) - {"actions"})
    if extra:
        raise ActionMapError(f"{path}: unknown top-level keys {extra} (only 'actions' is read)")
    return parse_action_map(data["actions"], str(path))
