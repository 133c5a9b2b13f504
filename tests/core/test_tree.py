"""TreeNode and flatten: links, walks and the depth-ordered arrays, against a reference model."""

from __future__ import annotations

import numpy as np
import pytest
from campaign import cases
from hypothesis import given, settings
from hypothesis import strategies as st
from sinewy.core.tree import Flat, TreeError, TreeNode, flatten


class Node(TreeNode):
    __slots__ = ("name",)

    def __init__(self, name: str) -> None:
        super().__init__()
        self.name = name

    def __repr__(self) -> str:
        return f"Node({self.name})"


def names(nodes) -> list[str]:
    return [n.name for n in nodes]


def sample() -> dict[str, Node]:
    """root(a(a1, a2(x)), b, c(c1))"""
    n = {k: Node(k) for k in ("root", "a", "a1", "a2", "x", "b", "c", "c1")}
    n["root"].add_child(n["a"])
    n["root"].add_child(n["c"])
    n["root"].add_child(n["b"], after=n["a"])
    n["a"].add_child(n["a2"])
    n["a"].add_child(n["a1"], first=True)
    n["a2"].add_child(n["x"])
    n["c"].add_child(n["c1"])
    return n


def test_links_depth_and_walks() -> None:
    n = sample()
    root, a, b, c = n["root"], n["a"], n["b"], n["c"]
    assert root.first_child is a and root.last_child is c
    assert a.next_sibling is b and b.prev_sibling is a and b.next_sibling is c
    assert a.prev_sibling is None and c.next_sibling is None and n["x"].parent is n["a2"]
    assert [n[k].depth for k in ("root", "a", "a2", "x")] == [0, 1, 2, 3]
    assert n["x"].root is root
    order = ["root", "a", "a1", "a2", "x", "b", "c", "c1"]
    assert names(root.walk()) == order
    assert names(root.walk_reverse()) == order[::-1]
    assert names(a.walk()) == ["a", "a1", "a2", "x"]  # a subtree stops at its own root
    assert names(a.walk_reverse()) == ["x", "a2", "a1", "a"]
    assert names(b.walk()) == ["b"] and names(b.walk_reverse()) == ["b"]
    assert names(root.children()) == ["a", "b", "c"]


def test_detach_and_move_a_subtree() -> None:
    n = sample()
    a2 = n["a2"].detach()
    assert a2.parent is None and n["a"].last_child is n["a1"] and n["a1"].next_sibling is None
    assert names(a2.walk()) == ["a2", "x"]  # the subtree comes along
    n["c"].add_child(a2, after=n["c1"])
    assert names(n["root"].walk()) == ["root", "a", "a1", "b", "c", "c1", "a2", "x"]
    assert n["x"].depth == 3
    n["b"].detach().detach()  # detaching a root is a no-op
    assert names(n["root"].children()) == ["a", "c"]


def test_bad_edits_are_refused() -> None:
    n = sample()
    with pytest.raises(TreeError, match="already has a parent"):
        n["b"].add_child(n["x"])
    with pytest.raises(TreeError, match="cycle"):
        n["x"].add_child(n["root"])
    lone = Node("lone")
    with pytest.raises(TreeError, match="cycle"):
        lone.add_child(lone)
    with pytest.raises(TreeError, match="not a child"):
        n["b"].add_child(Node("new"), after=n["x"])
    assert names(n["root"].walk()) == ["root", "a", "a1", "a2", "x", "b", "c", "c1"]


def test_flatten_depth_order_parents_and_levels() -> None:
    n = sample()
    other = Node("other")
    other.add_child(Node("o1"))
    flat = flatten([n["root"], other])
    assert isinstance(flat, Flat) and len(flat) == 10
    assert names(flat.nodes) == ["root", "other", "a", "b", "c", "o1", "a1", "a2", "c1", "x"]
    assert flat.parents.dtype == np.int32 and flat.levels.dtype == np.int32
    assert flat.parents.tolist() == [-1, -1, 0, 0, 0, 1, 2, 2, 4, 7]
    assert flat.levels.tolist() == [[0, 2], [2, 6], [6, 9], [9, 10]]
    single = flatten(n["a"])
    assert names(single.nodes) == ["a", "a1", "a2", "x"]
    assert single.parents.tolist() == [-1, 0, 0, 2]
    empty = flatten([])
    assert empty.parents.shape == (0,) and empty.levels.shape == (0, 2)
    with pytest.raises(TreeError, match="inside"):
        flatten([n["root"], n["x"]])
    with pytest.raises(TreeError, match="twice"):
        flatten([n["a"], n["a"]])


def test_flatten_drives_a_level_by_level_world_pass() -> None:
    """The point of the magic table: world = world[parent] @ local, one level at a time."""
    n = sample()
    flat = flatten(n["root"])
    rng = np.random.default_rng(3)
    local = rng.normal(size=(len(flat), 4, 4)).astype(np.float64)
    world = np.empty_like(local)
    start, end = flat.levels[0]
    world[start:end] = local[start:end]
    for start, end in flat.levels[1:]:
        world[start:end] = world[flat.parents[start:end]] @ local[start:end]
    index = {id(node): i for i, node in enumerate(flat.nodes)}
    for node in n["root"].walk():
        expect = local[index[id(node)]]
        parent = node.parent
        while parent is not None:
            expect = local[index[id(parent)]] @ expect
            parent = parent.parent
        np.testing.assert_allclose(world[index[id(node)]], expect, rtol=1e-10)


# -- random edits against a reference model (parent pointer + ordered child lists) -------------

edits = st.lists(st.tuples(st.sampled_from(["add", "add_after", "add_first", "detach", "move"]),
                           st.integers(0, 10_000), st.integers(0, 10_000)), max_size=60)


def model_walk(children: dict[int, list[int]], node: int) -> list[int]:
    out = [node]
    for child in children[node]:
        out += model_walk(children, child)
    return out


def check_against_model(operations: list[tuple[str, int, int]]) -> None:
    nodes = [Node(str(i)) for i in range(12)]
    parent: dict[int, int | None] = dict.fromkeys(range(12))
    children: dict[int, list[int]] = {i: [] for i in range(12)}

    def ancestors(i: int | None) -> list[int]:
        out = []
        while i is not None:
            out.append(i)
            i = parent[i]
        return out

    for op, p, q in operations:
        i, j = p % 12, q % 12
        if op == "detach":
            nodes[i].detach()
            if parent[i] is not None:
                children[parent[i]].remove(i)
                parent[i] = None
        elif op == "move":  # detach i and attach it under j when that is legal
            if i in ancestors(j):
                with pytest.raises(TreeError):
                    nodes[j].add_child(nodes[i].detach())
            else:
                nodes[j].add_child(nodes[i].detach())
            if parent[i] is not None:
                children[parent[i]].remove(i)
            parent[i] = None
            if i not in ancestors(j):
                parent[i] = j
                children[j].append(i)
        elif parent[i] is not None or i in ancestors(j):
            with pytest.raises(TreeError):
                nodes[j].add_child(nodes[i])
        elif op == "add_after" and children[j]:
            after = children[j][q % len(children[j])]
            nodes[j].add_child(nodes[i], after=nodes[after])
            children[j].insert(children[j].index(after) + 1, i)
            parent[i] = j
        else:
            nodes[j].add_child(nodes[i], first=op == "add_first")
            children[j].insert(0 if op == "add_first" else len(children[j]), i)
            parent[i] = j
        for k in range(12):
            node = nodes[k]
            assert (node.parent is None) == (parent[k] is None)
            if parent[k] is not None:
                assert node.parent is nodes[parent[k]]
            kids = [nodes[c] for c in children[k]]
            assert list(node.children()) == kids
            assert node.first_child is (kids[0] if kids else None)
            assert node.last_child is (kids[-1] if kids else None)
            assert node.depth == len(ancestors(k)) - 1
            walk = [nodes[w] for w in model_walk(children, k)]
            assert list(node.walk()) == walk
            assert list(node.walk_reverse()) == walk[::-1]
    roots = [nodes[k] for k in range(12) if parent[k] is None]
    flat = flatten(roots)
    assert len(flat) == 12 and sorted(map(id, flat.nodes)) == sorted(map(id, nodes))
    index = {id(node): i for i, node in enumerate(flat.nodes)}
    for k, node in enumerate(nodes):
        row = index[id(node)]
        expect = -1 if parent[k] is None else index[id(nodes[parent[k]])]
        assert flat.parents[row] == expect and expect < row
    depth = np.array([node.depth for node in flat.nodes])
    for d, (start, end) in enumerate(flat.levels):
        assert (depth[start:end] == d).all()
    assert flat.levels[-1, 1] == 12 and (flat.levels[1:, 0] == flat.levels[:-1, 1]).all()


test_random_edits_match_a_reference_model = settings(max_examples=120, deadline=None)(
    given(edits)(check_against_model))
test_random_edits_long = pytest.mark.slow(settings(max_examples=cases(3000, 200), deadline=None)(
    given(edits)(check_against_model)))


def test_deep_tree_walks_without_recursion() -> None:
    """A 100k-deep chain: the walks are iterative, so no RecursionError."""
    root = Node("0")
    node = root
    for i in range(1, 100_000):
        node = node.add_child(Node(str(i)))
    assert sum(1 for _ in root.walk()) == 100_000
    first = next(iter(root.walk_reverse()))
    assert first is node and node.depth == 99_999
    flat = flatten(root)
    assert flat.levels.shape == (100_000, 2)
