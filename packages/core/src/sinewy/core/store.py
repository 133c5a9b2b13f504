"""Table-backed components: one ``Store`` keeps esper's components of one type bound to rows.

A component class that mixes in ``TableRow`` keeps its values in its own ``_values`` until a
``Store`` adopts it, then in its row of one of the store's tables; when the entity or the
component goes, the store copies the row back into ``_values`` (the component keeps its
values) and drops the row. ``Transforms``, ``Sprites``, ``Collisions`` and ``Texts`` are stores::

    class Lights(Store):
        kind = Light                                   # a TableRow component
        interpolated = ("position",)                   # previous_/latest_ columns per step

        def __init__(self, table, world):
            super().__init__(world)
            self.table = table

    lights.sync()        # adopt added components, release removed ones; True when any changed
    lights.end_step()    # after each fixed step: keep the values of the last two steps

``Watch(A, B)`` says whether the world's ``(entity, components)`` of a query changed, by
content: a renderer regroups only then.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import esper
import numpy as np
from sinewy.core.columns import Table, TableRow


def check_world(world: str | None, who: str) -> None:
    """Refuse to read components from another esper world than the App's."""
    if world is not None and esper.current_world != world:
        raise RuntimeError(
            f"{who}: esper's current world is {esper.current_world!r}, not the App's {world!r}; "
            "call it inside `with app.use_world():`"
        )


class Watch:
    """Whether esper's ``(entity, components)`` of a query changed since the last ``changed()``.

    It compares the query's result with a copy of the last one (pairs equal by entity id and
    component identity), so it depends only on what esper returns, not on how esper caches it;
    an unchanged query costs one pass of identity checks.
    """

    def __init__(self, *kinds: type) -> None:
        if not kinds:
            raise TypeError("Watch needs at least one component type")
        self.kinds = kinds
        self._last: list[Any] | None = None

    def current(self) -> list[Any]:
        """The query's result now: ``(entity, component)`` for one kind, else
        ``(entity, (components...))``."""
        if len(self.kinds) == 1:
            return esper.get_component(self.kinds[0])
        return esper.get_components(*self.kinds)

    def changed(self, result: list[Any] | None = None) -> bool:
        """Whether the query's result differs from the one seen at the last call (True at the
        first); ``result`` is ``current()`` when the caller has it already."""
        result = self.current() if result is None else result
        if self._last is not None and result == self._last:
            return False
        self._last = list(result)
        return True

    def forget(self) -> None:
        """Make the next ``changed()`` true (after a sync that stopped half-way)."""
        self._last = None


class Store:
    """The bound components of type ``kind`` in one esper world, by entity.

    Subclasses set ``kind`` and say where a row goes (``table_for``, default ``self.table``)
    and what it holds (``row_values``); ``interpolated`` names the columns that have
    ``previous_<c>`` and ``latest_<c>`` companions kept by ``end_step``. Components that are
    not ``TableRow`` (such as fonts' ``Text``) override ``adopt`` and ``disown``.
    """

    kind: type
    interpolated: tuple[str, ...] = ()
    table: Table

    def __init__(self, world: str | None = None) -> None:
        self.world = world
        self.bound: dict[int, Any] = {}
        """The bound component of each entity."""
        self._watch = Watch(self.kind)

    def __len__(self) -> int:
        return len(self.bound)

    def tables(self) -> Iterable[Table]:
        """Every table holding rows of this store (``end_step`` walks them)."""
        return (self.table,)

    def table_for(self, component: Any) -> Table:
        """The table ``component``'s row goes in."""
        return self.table

    def row_values(self, entity: int, component: Any) -> dict[str, Any]:
        """The values of ``component``'s new row: its own, and for each interpolated column the
        same value as previous and latest."""
        values = dict(component._values)
        for column in self.interpolated:
            values[f"previous_{column}"] = values[f"latest_{column}"] = values[column]
        return values

    def changed(self) -> bool:
        """Whether components of ``kind`` were added or removed since the last ``sync``."""
        check_world(self.world, type(self).__name__)
        return self._watch.changed()

    def sync(self) -> bool:
        """Adopt the components of ``kind`` added to the world, release those removed (also
        replaced ones); returns whether any changed. A component refused (``bind`` raising) is
        tried again at the next sync."""
        check_world(self.world, type(self).__name__)
        components = self._watch.current()
        if not self._watch.changed(components):
            return False
        try:
            live = dict(components)
            for entity in [e for e, c in self.bound.items() if live.get(e) is not c]:
                self.unbind(entity)
            for entity, component in components:
                if entity not in self.bound:
                    self.bind(entity, component)
        except BaseException:
            self._watch.forget()
            raise
        return True

    def bind(self, entity: int, component: Any) -> None:
        """Make ``component`` the bound component of ``entity`` (its values go into a row)."""
        owner = getattr(component, "_store", None)
        if owner is self and component.entity == entity:
            return
        if owner is not None:
            where = "another App's world" if owner is not self else f"entity {component.entity}"
            raise ValueError(
                f"entity {entity}: this {self.kind.__name__} is already the component of "
                f"{where}; give each entity its own {self.kind.__name__}"
            )
        self.adopt(entity, component)
        component._store, component.entity = self, entity
        self.bound[entity] = component

    def unbind(self, entity: int) -> None:
        """Release the component bound to ``entity`` (it keeps its values)."""
        component = self.bound.pop(entity)
        self.disown(entity, component)
        component._store, component.entity = None, None

    def adopt(self, entity: int, component: TableRow) -> None:
        """Give ``component`` a row holding its values."""
        table = self.table_for(component)
        table.add(entity, **self.row_values(entity, component))
        component._row_table = table

    def disown(self, entity: int, component: TableRow) -> None:
        """Copy ``component``'s row back into its own values and drop the row."""
        component._values = {name: np.array(component._live(name)) for name in component._values}
        table = component._row_table
        component._row_table = None
        if table is not None:
            table.remove(entity)

    def end_step(self) -> None:
        """After a fixed step: each interpolated column's latest value becomes the previous,
        the current one the latest (a frame draws between previous and latest)."""
        self.sync()
        for table in self.tables():
            for column in self.interpolated:
                latest = getattr(table, f"latest_{column}")
                getattr(table, f"previous_{column}")[:] = latest
                latest[:] = getattr(table, column)
