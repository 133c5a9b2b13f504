"""Game states: a typed current state per ``Enum`` type, changed at frame boundaries (compare
Bevy's ``States``, ``NextState``, ``OnEnter``, ``OnExit``, ``in_state`` and ``DespawnOnExit``).

    class Screen(enum.Enum):
        TITLE = enum.auto()
        PLAYING = enum.auto()

    app.init_state(Screen.TITLE)
    app.add_system(spawn_level, OnEnter(Screen.PLAYING))
    app.add_system(move_player, Stage.UPDATE, run_if=in_state(Screen.PLAYING))
    app.spawn(Player(), DespawnOnExit(Screen.PLAYING))
    app.set_state(Screen.PLAYING)      # from a system: takes effect when the next frame starts

At the start of each frame, before INPUT, every state type with a pending change (in the order
the types were initialised) runs ``OnExit(old)`` systems, despawns the entities tagged
``DespawnOnExit(old)``, becomes the new state and runs ``OnEnter(new)`` systems. The initial
state is entered at the start of the first frame. A change asked for during a transition waits
for the next frame boundary; setting the current state again leaves and re-enters it.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import TYPE_CHECKING

import esper
from sinewy.core.errors import SinewyError
from sinewy.core.schedule import OnEnter, OnExit

if TYPE_CHECKING:
    from collections.abc import Callable

    from sinewy.core.app import App


@dataclass(frozen=True)
class DespawnOnExit:
    """Component: despawn the entity (from the world and every table) when ``state`` ends."""

    state: enum.Enum


class in_state:
    """Run condition: true while ``state`` is the current state of its type."""

    def __init__(self, state: enum.Enum) -> None:
        if not isinstance(state, enum.Enum):
            raise TypeError(f"in_state: expected an Enum member, got {state!r}")
        self.state = state

    def __call__(self, app: App) -> bool:
        return app.state(type(self.state)) is self.state

    def __repr__(self) -> str:
        return f"in_state({type(self.state).__name__}.{self.state.name})"


class StateError(SinewyError, KeyError):
    """A state type that was never initialised with ``app.init_state``."""

    def __str__(self) -> str:
        return str(self.args[0])


class States:
    """The App's states: current and pending per Enum type (``app.init_state`` and friends)."""

    def __init__(self) -> None:
        self._current: dict[type[enum.Enum], enum.Enum | None] = {}
        self._pending: dict[type[enum.Enum], enum.Enum] = {}

    def init(self, state: enum.Enum) -> None:
        """Add ``type(state)`` with ``state`` as its initial state (entered at the next frame
        boundary); a type already there is an error."""
        if not isinstance(state, enum.Enum):
            raise TypeError(f"App.init_state: expected an Enum member, got {state!r}")
        kind = type(state)
        if kind in self._current:
            raise ValueError(f"App.init_state: {kind.__name__} is already a state of this App")
        self._current[kind] = None
        self._pending[kind] = state

    def current(self, kind: type[enum.Enum]) -> enum.Enum:
        """The current state of ``kind`` (the initial one until the first frame enters it)."""
        if kind not in self._current:
            raise StateError(_not_initialised(kind))
        current = self._current[kind]
        return self._pending[kind] if current is None else current

    def set(self, state: enum.Enum) -> None:
        """Ask for ``state`` at the next frame boundary (the last request of a frame wins)."""
        kind = type(state)
        if kind not in self._current:
            raise StateError(_not_initialised(kind))
        self._pending[kind] = state

    def apply(self, app: App, run: Callable[[OnEnter | OnExit], None]) -> None:
        """Make the pending changes (see the module docstring); ``run(schedule)`` runs the
        systems of a transition schedule."""
        if not self._pending:
            return
        pending, self._pending = self._pending, {}
        for kind in [k for k in self._current if k in pending]:  # in the order initialised
            old, new = self._current[kind], pending[kind]
            if old is not None:
                run(OnExit(old))
                _despawn_tagged(app, old)
            self._current[kind] = new
            run(OnEnter(new))


def _despawn_tagged(app: App, state: enum.Enum) -> None:
    with app.use_world():
        doomed = [e for e, tag in esper.get_component(DespawnOnExit) if tag.state is state]
    for entity in doomed:
        app.despawn(entity)


def _not_initialised(kind: type) -> str:
    return (f"App has no {kind.__name__} state: call app.init_state({kind.__name__}.<initial>) "
            f"first")
