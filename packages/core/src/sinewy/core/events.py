"""Events: values sent by systems, readable during the frame they are sent and the next one."""

from __future__ import annotations

from typing import Any, TypeVar

T = TypeVar("T")


class Events:
    """The App's event queues: this frame's and the previous frame's, by exact type, with one
    read cursor per (reader, type) so that each reader gets each event once."""

    def __init__(self) -> None:
        self._current: dict[type, list[tuple[int, Any]]] = {}
        self._last: dict[type, list[tuple[int, Any]]] = {}
        self._seq = 0
        self._cursors: dict[tuple[Any, type], int] = {}

    def send(self, event: Any) -> None:
        """Queue ``event`` under its type."""
        self._seq += 1
        self._current.setdefault(type(event), []).append((self._seq, event))

    def read(self, kind: type[T], reader: Any = None) -> list[T]:
        """Events of exactly ``kind`` of this frame and the last; with a ``reader`` (a system),
        only those it has not read yet."""
        sent = [*self._last.get(kind, ()), *self._current.get(kind, ())]
        if reader is None:
            return [event for _, event in sent]
        key = (reader, kind)
        seen = self._cursors.get(key, 0)
        self._cursors[key] = self._seq
        return [event for seq, event in sent if seq > seen]

    def next_frame(self) -> None:
        """A new frame: the previous frame's events expire, this frame's become the last."""
        self._last, self._current = self._current, {}
