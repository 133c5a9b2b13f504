"""Tree benchmark: ``tree.walk_reverse.100k``.

A reverse pre-order walk (children before parents, as a bottom-up pass needs) over a 100k-node
tree of random shape. sinewy: ``root.walk_reverse()``, stackless over the intrusive links.
Baseline, in the same process: build the forward pre-order list with ``walk()`` and reverse it.
"""

from __future__ import annotations

import gc
import random

from _common import best_time, record
from sinewy.core.tree import TreeNode, flatten

N = 100_000


class Bone(TreeNode):
    __slots__ = ("index",)

    def __init__(self, index: int) -> None:
        super().__init__()
        self.index = index


def build(n: int) -> Bone:
    """A random tree: node i hangs under one of the 64 nodes before it (depth ~ log-ish)."""
    rng = random.Random(11)
    nodes = [Bone(0)]
    for i in range(1, n):
        parent = nodes[max(0, i - 1 - rng.randrange(64))]
        nodes.append(parent.add_child(Bone(i)))
    return nodes[0]


def main() -> None:
    root = build(N)
    gc.collect()
    gc.freeze()  # the 100k nodes are long-lived: keep collector passes over them out of the timing
    reverse = list(root.walk_reverse())
    forward = list(root.walk())
    forward.reverse()
    assert reverse == forward and len(reverse) == N

    value = best_time(lambda: list(root.walk_reverse()), repeat=7) * 1e3

    def baseline() -> list[TreeNode]:
        nodes = list(root.walk())
        nodes.reverse()
        return nodes

    base = best_time(baseline, repeat=7) * 1e3
    flat = flatten(root)
    record("tree.walk_reverse.100k", value, "ms", "list(walk()) then reverse", base,
           {"nodes": N, "depth_levels": len(flat.levels)})


if __name__ == "__main__":
    main()
