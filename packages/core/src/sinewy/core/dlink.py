"""Intrusive doubly-linked list: the links live in the items themselves.

Subclass ``DLink`` and keep the objects in a ``DList``; push, insert and remove are O(1), and a
node knows its list, so removing a node from a list it is not in is an error, not a corruption.
A node is in at most one list at a time. ``sinewy.core.tree`` builds its sibling chains from the
same links (``link`` / ``unlink`` work on any owner with ``_head`` and ``_tail``).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any, Generic, TypeVar

from sinewy.core.errors import SinewyError

__all__ = ["DLink", "DList", "LinkError", "link", "unlink"]

N = TypeVar("N", bound="DLink")


class LinkError(SinewyError, ValueError):
    """A node was inserted while already linked, or removed from a list it is not in."""


class DLink:
    """An intrusive list node; subclass it (adding ``__slots__`` keeps nodes small) and call
    ``super().__init__()``."""

    __slots__ = ("_next", "_owner", "_prev")

    def __init__(self) -> None:
        self._prev: Any = None
        self._next: Any = None
        self._owner: Any = None

    @property
    def linked(self) -> bool:
        """Whether the node is in a list (or a tree)."""
        return self._owner is not None


def link(owner: Any, node: DLink, after: DLink | None) -> None:
    """Insert ``node`` into ``owner``'s chain after ``after`` (None: at the front). O(1)."""
    if node._owner is not None:
        raise LinkError(f"{node!r} is already linked; remove it first")
    if after is None:
        nxt = owner._head
        owner._head = node
    else:
        if after._owner is not owner:
            raise LinkError(f"{after!r} is not in {owner!r}")
        nxt = after._next
        after._next = node
    node._prev = after
    node._next = nxt
    node._owner = owner
    if nxt is None:
        owner._tail = node
    else:
        nxt._prev = node


def unlink(owner: Any, node: DLink) -> None:
    """Take ``node`` out of ``owner``'s chain. O(1)."""
    if node._owner is not owner:
        raise LinkError(f"{node!r} is not in {owner!r}")
    prev, nxt = node._prev, node._next
    if prev is None:
        owner._head = nxt
    else:
        prev._next = nxt
    if nxt is None:
        owner._tail = prev
    else:
        nxt._prev = prev
    node._prev = node._next = node._owner = None


class DList(Generic[N]):
    """A doubly-linked list of ``DLink`` nodes; iterate it forward or with ``reversed()``.

    Iteration tolerates removing the node just yielded.
    """

    __slots__ = ("_head", "_len", "_tail")

    def __init__(self) -> None:
        self._head: N | None = None
        self._tail: N | None = None
        self._len = 0

    @property
    def first(self) -> N | None:
        """The first node (None when empty)."""
        return self._head

    @property
    def last(self) -> N | None:
        """The last node (None when empty)."""
        return self._tail

    def push_front(self, node: N) -> N:
        """Insert ``node`` first; returns it."""
        link(self, node, None)
        self._len += 1
        return node

    def push_back(self, node: N) -> N:
        """Insert ``node`` last; returns it."""
        link(self, node, self._tail)
        self._len += 1
        return node

    def insert_after(self, node: N, ref: N) -> N:
        """Insert ``node`` just after ``ref`` (which must be in this list); returns it."""
        if ref._owner is not self:
            raise LinkError(f"insert_after: {ref!r} is not in this list")
        link(self, node, ref)
        self._len += 1
        return node

    def insert_before(self, node: N, ref: N) -> N:
        """Insert ``node`` just before ``ref`` (which must be in this list); returns it."""
        if ref._owner is not self:
            raise LinkError(f"insert_before: {ref!r} is not in this list")
        link(self, node, ref._prev)
        self._len += 1
        return node

    def remove(self, node: N) -> N:
        """Take ``node`` out of this list; returns it."""
        unlink(self, node)
        self._len -= 1
        return node

    def pop_front(self) -> N:
        """Remove and return the first node."""
        if self._head is None:
            raise IndexError("pop_front from an empty DList")
        return self.remove(self._head)

    def pop_back(self) -> N:
        """Remove and return the last node."""
        if self._tail is None:
            raise IndexError("pop_back from an empty DList")
        return self.remove(self._tail)

    def clear(self) -> None:
        """Unlink every node."""
        while self._head is not None:
            self.remove(self._head)

    def __len__(self) -> int:
        return self._len

    def __bool__(self) -> bool:
        return self._head is not None

    def __contains__(self, node: object) -> bool:
        return isinstance(node, DLink) and node._owner is self

    def __iter__(self) -> Iterator[N]:
        node = self._head
        while node is not None:
            nxt = node._next
            yield node
            node = nxt

    def __reversed__(self) -> Iterator[N]:
        node = self._tail
        while node is not None:
            prev = node._prev
            yield node
            node = prev

    def __repr__(self) -> str:
        return f"DList(len={self._len})"
