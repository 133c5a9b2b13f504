"""Transforms: position, rotation (xyzw) and scale of an entity, parented through the core tree.

The numbers live in one ``Table`` (structure of arrays); world matrices are computed once per
frame for all transforms at once, one vectorised step per depth level of the hierarchy.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from sinewy.core.columns import Table, TableRow
from sinewy.core.errors import SinewyError
from sinewy.core.math import nlerp, trs_compose, world_matrices
from sinewy.core.store import Store, check_world
from sinewy.core.tree import TreeNode, flatten

__all__ = ["TRANSFORM_COLUMNS", "Transform", "TransformError", "Transforms", "check_world"]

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


class Transforms(Store):
    """Resource: the table of every Transform in the App's world and their world matrices.

    ``update(alpha)`` syncs with the esper world (new and deleted Transform components), then
    computes all world matrices. ``end_step()`` runs after each fixed step: it keeps the values
    of the last two steps so that a frame draws ``previous + (current - previous) * alpha``
    (``interpolate = False`` draws the current values).
    """

    kind = Transform
    interpolated = _VALUES

    def __init__(self, table: Table, world: str | None = None) -> None:
        super().__init__(world)
        self.table = table
        self.interpolate = True
        self.hierarchy_changed = True
        self._rows = np.zeros(0, np.intp)
        self._parents = np.zeros(0, np.intp)
        self._levels = np.zeros((0, 2), np.intp)
        self._world = np.zeros((0, 4, 4), np.float32)

    def bind(self, entity: int, transform: Transform) -> None:
        """Store ``transform``'s values in the table under ``entity``."""
        try:
            super().bind(entity, transform)
        except ValueError as exc:
            raise TransformError(str(exc)) from None
        self.hierarchy_changed = True

    def row_values(self, entity: int, transform: Transform) -> dict[str, np.ndarray]:
        return {**super().row_values(entity, transform), "world": np.eye(4, dtype=np.float32)}

    def unbind(self, entity: int) -> None:
        """Forget the transform of a deleted entity (it keeps its values); its children become
        roots."""
        transform = self.bound[entity]
        super().unbind(entity)
        for child in list(transform.children()):
            child.detach()
        transform.detach()
        self.hierarchy_changed = True

    def _rebuild_order(self) -> None:
        roots = [t for t in self.bound.values() if t.parent is None]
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
        if len(rows) != len(self.bound):
            reached = {id(node) for node in flat.nodes}
            lost = next(e for e, t in self.bound.items() if id(t) not in reached)
            raise TransformError(
                f"the Transform of entity {lost} has a parent that is not the component of any "
                "entity: add every Transform of a hierarchy to an entity"
            )
        self._rows = rows
        self._parents = np.asarray(flat.parents, np.intp)
        self._levels = np.asarray(flat.levels, np.intp)
        self._world = np.empty((len(rows), 4, 4), np.float32)
        self.hierarchy_changed = False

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
