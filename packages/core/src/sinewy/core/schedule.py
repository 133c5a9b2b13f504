"""When systems run: the stages of a frame, the order labels within a stage, the schedules of
state transitions, and the App's list of systems in run order.

A system is a function ``system(app) -> None``. It runs in a ``Stage`` (once per frame, or once
per fixed step for UPDATE) or in the schedule of a state transition (``OnEnter(state)``,
``OnExit(state)``), at an ``Order`` label within it, and only while its ``run_if`` condition (a
function ``condition(app) -> bool``, such as ``in_state(...)``) holds.
"""

from __future__ import annotations

import enum
import inspect
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from sinewy.core.app import App

System = Callable[["App"], None]
Condition = Callable[["App"], bool]


class Stage(enum.IntEnum):
    """Where a system runs. STARTUP and SHUTDOWN once per run, UPDATE once per fixed step, the
    others once per frame, in this order."""

    STARTUP = 0
    INPUT = 1
    UPDATE = 2
    COLLISION = 3
    ANIMATION = 4
    RENDER = 5
    SHUTDOWN = 6


class Order(enum.Enum):
    """Where a system runs within its stage (compare Bevy's system sets ``First``, ``PreUpdate``,
    ``Update``, ``PostUpdate``, ``Last``); systems with the same label run in the order added.

    FIRST: plugins that bring the world up to date before anyone reads it (input reads the
    devices here). EARLY: work that game systems rely on. DEFAULT: game systems. LATE: work on
    what the game systems did. LAST: plugins that close the stage (render keeps the step's
    transforms for interpolation at the end of UPDATE, and draws the frame at the end of RENDER).
    """

    FIRST = 0
    EARLY = 1
    DEFAULT = 2
    LATE = 3
    LAST = 4


@dataclass(frozen=True)
class OnEnter:
    """The schedule run when ``state`` becomes current (at a frame boundary)."""

    state: enum.Enum

    def __str__(self) -> str:
        return f"OnEnter({_state_name(self.state)})"


@dataclass(frozen=True)
class OnExit:
    """The schedule run when ``state`` stops being current (at a frame boundary)."""

    state: enum.Enum

    def __str__(self) -> str:
        return f"OnExit({_state_name(self.state)})"


Schedule = Stage | OnEnter | OnExit


def _state_name(state: enum.Enum) -> str:
    return f"{type(state).__name__}.{state.name}"


@dataclass(frozen=True)
class SystemEntry:
    """One added system: where and when it runs, and the plugin whose build added it (None for
    systems added outside a plugin's build, such as a game's ``setup``)."""

    system: System
    schedule: Schedule
    order: Order
    plugin: str | None
    run_if: Condition | None = None

    @property
    def name(self) -> str:
        """The system's qualified name (``module.function``)."""
        return _callable_name(self.system)


def _callable_name(function: Any) -> str:
    name = getattr(function, "__qualname__", None) or type(function).__qualname__
    module = getattr(function, "__module__", None)
    return f"{module}.{name}" if module else name


class Systems:
    """The App's systems per schedule, in run order (by ``Order``, then as added)."""

    def __init__(self) -> None:
        self._entries: dict[Schedule, list[SystemEntry]] = {}

    def add(self, entry: SystemEntry) -> None:
        """Insert ``entry`` after every entry of its schedule with the same or an earlier label.
        A schedule being run keeps the list it started with (the next run sees the new one)."""
        entries = list(self._entries.get(entry.schedule, ()))
        at = sum(1 for e in entries if e.order.value <= entry.order.value)
        entries.insert(at, entry)
        self._entries[entry.schedule] = entries

    def of(self, schedule: Schedule) -> list[SystemEntry]:
        """The entries of ``schedule`` in run order (the list itself: do not change it)."""
        return self._entries.get(schedule, [])

    def schedules(self) -> list[Schedule]:
        """Every schedule with systems: the stages in frame order, then the state schedules in
        the order their first system was added."""
        stages = sorted(s for s in self._entries if isinstance(s, Stage))
        return [*stages, *(s for s in self._entries if not isinstance(s, Stage))]


def check_system(what: str, function: Any) -> None:
    """Refuse ``function`` unless it can be called as ``function(app)``; ``TypeError`` naming it
    and saying why (``what`` is the caller, for the message)."""
    if not callable(function):
        raise TypeError(f"{what}: expected a function f(app), got {function!r}")
    try:
        signature = inspect.signature(function)
    except (TypeError, ValueError):  # no signature to inspect (some builtins): let it be
        return
    try:
        signature.bind(None)
    except TypeError as exc:
        raise TypeError(
            f"{what}: {_callable_name(function)}{signature} cannot be called as "
            f"f(app): {exc}; a system takes the App as its one argument"
        ) from None


def check_order(what: str, order: Any) -> Order:
    """``order`` if it is an ``Order`` label, else a ``TypeError`` listing the labels."""
    if isinstance(order, Order):
        return order
    labels = ", ".join(f"Order.{o.name}" for o in Order)
    raise TypeError(f"{what}: order must be one of {labels}; got {order!r}")


def check_schedule(what: str, schedule: Any) -> Schedule:
    """``schedule`` if it is a ``Stage``, ``OnEnter`` or ``OnExit``, else a ``TypeError``."""
    if isinstance(schedule, Stage | OnEnter | OnExit):
        if isinstance(schedule, OnEnter | OnExit) and not isinstance(schedule.state, enum.Enum):
            raise TypeError(f"{what}: {type(schedule).__name__} takes an Enum member, "
                            f"got {schedule.state!r}")
        return schedule
    raise TypeError(
        f"{what}: expected a Stage, OnEnter(state) or OnExit(state), got {schedule!r}"
    )
