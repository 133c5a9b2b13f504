"""Intrusive N-ary tree on ``DLink``: siblings are a doubly-linked chain owned by the parent.

Adding or detaching a subtree is O(1) (adding one that has children checks for cycles, O(depth));
walks are iterative and use no stack. ``flatten`` turns trees into the depth-ordered parent-index
array and depth-level ranges that vectorised world-transform passes run over.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from sinewy.core.dlink import DLink, LinkError, link, unlink

__all__ = ["Flat", "TreeError", "TreeNode", "flatten"]


class TreeError(LinkError):
    """A tree edit that would break the tree (a cycle, a node that already has a parent)."""


class TreeNode(DLink):
    """A tree node; subclass it (and call ``super().__init__()``).

    The parent owns the chain of its children; the sibling links are the ``DLink`` links, so a
    tree node cannot also sit in a ``DList``.
    """

    __slots__ = ("_head", "_tail")

    def __init__(self) -> None:
        super().__init__()
        self._head: Any = None
        self._tail: Any = None

    @property
    def parent(self) -> Any:
        """The parent node (None for a root)."""
        return self._owner

    @property
    def first_child(self) -> Any:
        """The first child (None for a leaf)."""
        return self._head

    @property
    def last_child(self) -> Any:
        """The last child (None for a leaf)."""
        return self._tail

    @property
    def prev_sibling(self) -> Any:
        """The previous sibling (None for the first child)."""
        return self._prev

    @property
    def next_sibling(self) -> Any:
        """The next sibling (None for the last child)."""
        return self._next

    @property
    def depth(self) -> int:
        """Number of ancestors (0 for a root)."""
        depth = 0
        node = self._owner
        while node is not None:
            depth += 1
            node = node._owner
        return depth

    @property
    def root(self) -> Any:
        """The root of this node's tree (itself for a root)."""
        node = self
        while node._owner is not None:
            node = node._owner
        return node

    def add_child(self, child: TreeNode, after: TreeNode | None = None, *,
                  first: bool = False) -> TreeNode:
        """Attach ``child`` (a root, with its subtree) after the child ``after``.

        Without ``after`` it becomes the last child, or the first with ``first=True``.
        Returns ``child``.
        """
        if child._owner is not None:
            raise TreeError(f"{child!r} already has a parent; detach() it first")
        if child._head is not None or child is self:  # only a node with children can be above
            node = self
            while node is not None:
                if node is child:
                    raise TreeError(f"adding {child!r} under {self!r} would make a cycle")
                node = node._owner
        if after is not None and after._owner is not self:
            raise TreeError(f"{after!r} is not a child of {self!r}")
        link(self, child, after if after is not None or first else self._tail)
        return child

    def detach(self) -> TreeNode:
        """Cut this subtree from its parent (no-op for a root); returns self."""
        if self._owner is not None:
            unlink(self._owner, self)
        return self

    def children(self) -> Iterator[Any]:
        """The children, first to last (tolerates detaching the child just yielded)."""
        node = self._head
        while node is not None:
            nxt = node._next
            yield node
            node = nxt

    def walk(self) -> Iterator[Any]:
        """This subtree in pre-order (parents before children). Do not restructure while walking."""
        node: Any = self
        while True:
            yield node
            child = node._head
            if child is not None:
                node = child
                continue
            while node is not self:  # climb to the nearest ancestor with a next sibling
                nxt = node._next
                if nxt is not None:
                    node = nxt
                    break
                node = node._owner
            else:
                return

    def walk_reverse(self) -> Iterator[Any]:
        """The exact reverse of ``walk()`` (children before parents, last child first)."""
        node: Any = self
        while (tail := node._tail) is not None:
            node = tail
        while node is not self:
            yield node
            prev = node._prev
            if prev is None:
                node = node._owner
            else:  # the pre-order predecessor: the deepest last descendant of the prev sibling
                node = prev
                while (tail := node._tail) is not None:
                    node = tail
        yield self

    def __repr__(self) -> str:
        return f"<{type(self).__name__} at {id(self):#x}>"


@dataclass(frozen=True, slots=True)
class Flat:
    """Trees flattened in depth order (breadth-first, level by level).

    ``parents[i] < i`` (-1 for roots) and rows ``levels[d, 0]:levels[d, 1]`` are depth ``d``, so
    ``world[a:b] = world[parents[a:b]] @ local[a:b]`` level by level computes every world matrix.
    """

    nodes: list[Any]
    parents: np.ndarray  # int32 (N,)
    levels: np.ndarray  # int32 (L, 2)

    def __len__(self) -> int:
        return len(self.nodes)


def flatten(root_or_roots: TreeNode | Iterable[TreeNode]) -> Flat:
    """Flatten one tree or several (each given node counts as a root, parent -1)."""
    roots = [root_or_roots] if isinstance(root_or_roots, TreeNode) else list(root_or_roots)
    given = {id(root) for root in roots}
    if len(given) != len(roots):
        raise TreeError("flatten: a root is given twice")
    for root in roots:
        if not isinstance(root, TreeNode):
            raise TypeError(f"flatten: expected TreeNode roots, got {type(root).__name__}")
        node = root._owner
        while node is not None:
            if id(node) in given:
                raise TreeError(f"flatten: root {root!r} lies inside the tree of {node!r}")
            node = node._owner
    nodes: list[Any] = list(roots)
    parents: list[int] = [-1] * len(roots)
    levels: list[tuple[int, int]] = []
    start = 0
    while start < len(nodes):
        end = len(nodes)
        levels.append((start, end))
        append_node, append_parent = nodes.append, parents.append
        for i in range(start, end):
            child = nodes[i]._head
            while child is not None:
                append_node(child)
                append_parent(i)
                child = child._next
        start = end
    return Flat(nodes, np.array(parents, np.int32),
                np.array(levels, np.int32).reshape(-1, 2))
