"""Transforms: position, rotation (xyzw) and scale of an entity, parented through the core tree.

The numbers live in one ``Table`` (structure of arrays); world matrices are computed once per
frame for all transforms at once, one vectorised step per depth level of the hierarchy.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import esper
import numpy as np
from sinewy.core.columns import Table, TableRow
from sinewy.core.errors import SinewyError
from sinewy.core.math import nlerp, trs_compose, world_matrices
from sinewy.core.tree import TreeNode, flatten

if TYPE_CHECKING:
    from sinewy.core.columns import Table

TRANSFORM_COLUMNS = {
    "position": ((3,), np.float32),
    "rotation": ((4,), np.float32),
    "scale": ((3,), np.float32),
    "previous_position": ((3,), np.float32),
    "previous_rotation": ((4,), np.float32),
    "previous_scale": ((3,), np.float32),
    "latest_position": ((3,), np.float32),
    "latest_rotation": ((4,), np.float32),
    "latest_scale": ((3,), np.float32),
    "world": ((4, 4), np.float32),
}


_VALUES = ("position", "rotation", "scale")


class TransformError(SinewyError, ValueError):
    """A transform value of the wrong shape, or a hierarchy the store cannot use."""


def _vector(value: Sequence[float] | np.ndarray, size: int, field: str) -> np.ndarray:
    array = np.asarray(value, dtype=np.float32)
    if array.shape != (size,) or not np.all(np.isfinite(array)):
        raise TransformError(f"Transform.{field} = {value!r}: expected {size} finite numbers")
    return array


def _unit_quaternion(value: Sequence[float] | np.ndarray) -> np.ndarray:
    quat = _vector(value, 4, "rotation")
    norm = float(np.linalg.norm(quat))
    if norm < 1e-8:
        raise TransformError(f"Transform.rotation = {value!r}: expected a non-zero quaternion")
    return quat / np.float32(norm)


def check_world(world: str | None, who: str) -> None:
    """Refuse to read components from another esper world than the App's."""
    if world is not None and esper.current_world != world:
        raise RuntimeError(
            f"{who}: esper's current world is {esper.current_world!r}, not the App's {world!r}; "
            "call it inside `with app.use_world():`"
        )


class Transform(TreeNode, TableRow):
    """An entity's place: ``position`` (3), ``rotation`` (xyzw quaternion), ``scale`` (3).

    A component: add it to an entity (or use ``GameObject``). ``parent.add_child(child)`` makes
    the child's values relative to the parent. Reading a value gives a copy; assign to change it.
    ``world`` is the (4, 4) world matrix of the last rendered frame.
    """

    def __init__(
        self,
        position: Sequence[float] = (0.0, 0.0, 0.0),
        rotation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
        scale: Sequence[float] | float = (1.0, 1.0, 1.0),
    ) -> None:
        super().__init__()
        if np.isscalar(scale):
            scale = (scale, scale, scale)
        self._values = {
            "position": _vector(position, 3, "position"),
            "rotation": _unit_quaternion(rotation),
            "scale": _vector(scale, 3, "scale"),
        }
        self._store: Transforms | None = None
        self.entity: int | None = None

    def _table(self) -> Table | None:
        return None if self._store is None else self._store.table

    def _get(self, column: str) -> np.ndarray:
        return self._live(column).copy()

    @property
    def position(self) -> np.ndarray:
        """Position relative to the parent (copy)."""
        return self._get("position")

    @position.setter
    def position(self, value: Sequence[float]) -> None:
        self._set("position", _vector(value, 3, "position"))

    @property
    def rotation(self) -> np.ndarray:
        """Rotation relative to the parent, xyzw unit quaternion (copy)."""
        return self._get("rotation")

    @rotation.setter
    def rotation(self, value: Sequence[float]) -> None:
        self._set("rotation", _unit_quaternion(value))

    @property
    def scale(self) -> np.ndarray:
        """Scale relative to the parent (copy)."""
        return self._get("scale")

    @scale.setter
    def scale(self, value: Sequence[float] | float) -> None:
        if np.isscalar(value):
            value = (value, value, value)
        self._set("scale", _vector(value, 3, "scale"))

    @property
    def world(self) -> np.ndarray:
        """The world matrix computed for the last frame (identity before the first)."""
        if self._store is None:
            return np.eye(4, dtype=np.float32)
        return self._get("world")

    def add_child(
        self, child: TreeNode, after: TreeNode | None = None, *, first: bool = False
    ) -> TreeNode:
        """Parent ``child`` under this transform (see ``TreeNode.add_child``); returns it."""
        super().add_child(child, after, first=first)
        self._hierarchy_changed()
        if isinstance(child, Transform):
            child._hierarchy_changed()
        return child

    def detach(self) -> TreeNode:
        """Make this transform a root again; returns it."""
        super().detach()
        self._hierarchy_changed()
        return self

    def _hierarchy_changed(self) -> None:
        if self._store is not None:
            self._store.hierarchy_changed = True


class Transforms:
    """Resource: the table of every Transform in the App's world and their world matrices.

    ``update(alpha)`` syncs with the esper world (new and deleted Transform components), then
    computes all world matrices. ``end_step()`` runs after each fixed step: it keeps the values
    of the last two steps so that a frame draws ``previous + (current - previous) * alpha``
    (``interpolate = False`` draws the current values).
    """

    def __init__(self, table: Table, world: str | None = None) -> None:
        self.table = table
        self.world = world
        self.interpolate = True
        self.hierarchy_changed = True
        self._by_entity: dict[int, Transform] = {}
        self._seen: object = None
        self._rows = np.zeros(0, np.intp)
        self._parents = np.zeros(0, np.intp)
        self._levels = np.zeros((0, 2), np.intp)
        self._world = np.zeros((0, 4, 4), np.float32)

    def __len__(self) -> int:
        return len(self._by_entity)

    def sync(self) -> None:
        """Bind Transform components added to the world, unbind deleted ones."""
        check_world(self.world, "Transforms")
        components = esper.get_component(Transform)
        if components is self._seen:
            return
        self._seen = components
        live: set[int] = set()
        for entity, transform in components:
            live.add(entity)
            if transform._store is not self or transform.entity != entity:
                self.bind(entity, transform)
        for entity in [e for e in self._by_entity if e not in live]:
            self.unbind(entity)

    def bind(self, entity: int, transform: Transform) -> None:
        """Store ``transform``'s values in the table under ``entity``."""
        if transform._store is not None and transform._store is not self:
            raise TransformError(
                f"entity {entity}: this Transform already belongs to another App's world"
            )
        if transform._store is self:
            if transform.entity == entity:
                return
            raise TransformError(
                f"entity {entity}: this Transform is already the component of entity "
                f"{transform.entity}; give each entity its own Transform"
            )
        values = transform._values
        self.table.add(
            entity,
            position=values["position"],
            rotation=values["rotation"],
            scale=values["scale"],
            previous_position=values["position"],
            previous_rotation=values["rotation"],
            previous_scale=values["scale"],
            latest_position=values["position"],
            latest_rotation=values["rotation"],
            latest_scale=values["scale"],
            world=np.eye(4, dtype=np.float32),
        )
        transform._store = self
        transform.entity = entity
        self._by_entity[entity] = transform
        self.hierarchy_changed = True

    def unbind(self, entity: int) -> None:
        """Forget the transform of a deleted entity (it keeps its values); its children become
        roots."""
        transform = self._by_entity.pop(entity)
        transform._values = {name: transform._get(name) for name in _VALUES}
        self.table.remove(entity)
        transform._store = None
        transform.entity = None
        for child in list(transform.children()):
            child.detach()
        transform.detach()
        self.hierarchy_changed = True

    def _rebuild_order(self) -> None:
        roots = [t for t in self._by_entity.values() if t.parent is None]
        flat = flatten(roots)
        rows = np.empty(len(flat.nodes), np.intp)
        for index, node in enumerate(flat.nodes):
            if not isinstance(node, Transform) or node._store is not self:
                parent = node.parent
                raise TransformError(
                    f"a Transform under entity {getattr(parent, 'entity', None)} is not the "
                    "component of any entity: add every Transform of a hierarchy to an entity"
                )
            rows[index] = self.table.row(node.entity)
        if len(rows) != len(self._by_entity):
            reached = {id(node) for node in flat.nodes}
            lost = next(e for e, t in self._by_entity.items() if id(t) not in reached)
            raise TransformError(
                f"the Transform of entity {lost} has a parent that is not the component of any "
                "entity: add every Transform of a hierarchy to an entity"
            )
        self._rows = rows
        self._parents = np.asarray(flat.parents, np.intp)
        self._levels = np.asarray(flat.levels, np.intp)
        self._world = np.empty((len(rows), 4, 4), np.float32)
        self.hierarchy_changed = False

    def end_step(self) -> None:
        """After a fixed step: the latest values become the previous, the current the latest."""
        self.sync()
        table = self.table
        for column in _VALUES:
            latest = getattr(table, f"latest_{column}")
            getattr(table, f"previous_{column}")[:] = latest
            latest[:] = getattr(table, column)

    def update(self, alpha: float = 1.0) -> None:
        """Compute every world matrix, interpolating ``alpha`` of the way from the previous step."""
        self.sync()
        if self.hierarchy_changed:
            self._rebuild_order()
        if not len(self._rows):
            return
        table, rows = self.table, self._rows
        position, rotation, scale = table.position[rows], table.rotation[rows], table.scale[rows]
        if self.interpolate and alpha < 1.0:
            a = np.float32(max(alpha, 0.0))
            previous = table.previous_position[rows]
            position = previous + (position - previous) * a
            rotation = nlerp(table.previous_rotation[rows], rotation, a)
            previous = table.previous_scale[rows]
            scale = previous + (scale - previous) * a
        local = trs_compose(position, rotation, scale)
        table.world[rows] = world_matrices(local, self._parents, self._levels, out=self._world)
