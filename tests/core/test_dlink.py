"""DLink / DList: O(1) intrusive list operations against a Python list as the reference."""

from __future__ import annotations

import pytest
from campaign import cases
from hypothesis import given, settings
from hypothesis import strategies as st
from sinewy.core.dlink import DLink, DList, LinkError


class Item(DLink):
    __slots__ = ("value",)

    def __init__(self, value: int) -> None:
        super().__init__()
        self.value = value

    def __repr__(self) -> str:
        return f"Item({self.value})"


def values(lst: DList[Item]) -> list[int]:
    return [item.value for item in lst]


def test_push_insert_remove_and_both_directions() -> None:
    lst: DList[Item] = DList()
    a, b, c, d = Item(1), Item(2), Item(3), Item(4)
    lst.push_back(b)
    lst.push_front(a)
    lst.push_back(d)
    lst.insert_before(c, d)
    assert values(lst) == [1, 2, 3, 4]
    assert [i.value for i in reversed(lst)] == [4, 3, 2, 1]
    assert len(lst) == 4 and lst.first is a and lst.last is d
    lst.remove(b)
    assert values(lst) == [1, 3, 4] and not b.linked and b not in lst
    lst.insert_after(b, d)
    assert values(lst) == [1, 3, 4, 2] and lst.last is b
    assert lst.pop_front() is a and lst.pop_back() is b
    assert values(lst) == [3, 4]
    lst.clear()
    assert len(lst) == 0 and not lst and lst.first is None and lst.last is None
    assert not c.linked and not d.linked


def test_iteration_tolerates_removing_the_current_node() -> None:
    lst: DList[Item] = DList()
    for v in range(6):
        lst.push_back(Item(v))
    for item in lst:
        if item.value % 2:
            lst.remove(item)
    assert values(lst) == [0, 2, 4]
    for item in reversed(lst):
        lst.remove(item)
    assert len(lst) == 0


def test_misuse_is_an_error_not_a_corruption() -> None:
    one: DList[Item] = DList()
    two: DList[Item] = DList()
    a, b = Item(1), Item(2)
    one.push_back(a)
    with pytest.raises(LinkError, match="already linked"):
        two.push_back(a)
    with pytest.raises(LinkError, match="not in"):
        two.remove(a)
    with pytest.raises(LinkError, match="not in"):
        two.insert_after(b, a)
    with pytest.raises(LinkError, match="not in"):
        two.insert_before(b, a)
    with pytest.raises(IndexError):
        two.pop_front()
    with pytest.raises(IndexError):
        two.pop_back()
    assert values(one) == [1] and len(two) == 0 and not b.linked


ops = st.lists(st.tuples(st.sampled_from(["front", "back", "before", "after", "remove"]),
                         st.integers(0, 1000)), max_size=80)


def check_against_python_list(operations: list[tuple[str, int]]) -> None:
    lst: DList[Item] = DList()
    model: list[Item] = []
    counter = 0
    for op, pick in operations:
        if op in ("before", "after", "remove") and not model:
            continue
        if op == "remove":
            lst.remove(model.pop(pick % len(model)))
        else:
            counter += 1
            item = Item(counter)
            if op == "front":
                lst.push_front(item)
                model.insert(0, item)
            elif op == "back":
                lst.push_back(item)
                model.append(item)
            else:
                ref_index = pick % len(model)
                ref = model[ref_index]
                if op == "before":
                    lst.insert_before(item, ref)
                    model.insert(ref_index, item)
                else:
                    lst.insert_after(item, ref)
                    model.insert(ref_index + 1, item)
        assert list(lst) == model
        assert list(reversed(lst)) == model[::-1]
        assert len(lst) == len(model)
        assert lst.first is (model[0] if model else None)
        assert lst.last is (model[-1] if model else None)


test_random_operations_match_a_python_list = settings(max_examples=150, deadline=None)(
    given(ops)(check_against_python_list))
test_random_operations_long = pytest.mark.slow(
    settings(max_examples=cases(5000, 300), deadline=None)(given(ops)(check_against_python_list)))
