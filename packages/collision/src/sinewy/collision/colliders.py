"""Colliders (a component), the ``Collisions`` resource that tests them each frame, and the
enter / stay / exit events it sends.

A collider's sphere is placed by the entity's render ``Transform`` (its world matrix: the centre
is transformed, the radius scaled by the largest axis scale) or, without one, by the entity's row
in a table that ``Collisions.follow(table)`` names (its ``position`` column plus the collider's
centre). The values live in one core ``Table`` (``Collisions.table``): ``center``,
``local_radius``, ``layer``, ``mask`` as given, and ``position``, ``radius`` of the world sphere
computed in each frame's COLLISION stage.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import esper
import numpy as np
from sinewy.collision import _render
from sinewy.collision._arrays import take
from sinewy.collision.broadphase import Broadphase
from sinewy.collision.hierarchy import Hierarchy, Spheres
from sinewy.collision.raycast import RayHit, RayHits, RayIndex
from sinewy.collision.sphere import model_sphere
from sinewy.core.columns import Table, TableRow
from sinewy.core.errors import SinewyError
from sinewy.core.store import Store

if TYPE_CHECKING:
    from sinewy.core.app import App

ALL = 0xFFFFFFFF
_FLOAT32_MAX = float(np.finfo(np.float32).max)
COLLIDER_COLUMNS = {
    "center": ((3,), np.float32),
    "local_radius": ((), np.float32),
    "layer": ((), np.uint32),
    "mask": ((), np.uint32),
    "position": ((3,), np.float32),
    "radius": ((), np.float32),
}


class ColliderError(SinewyError, ValueError):
    """A collider with a bad value or without a place in the world; the message names the
    entity."""


class CollisionEnter(NamedTuple):
    """Entities ``a < b`` began to overlap this frame."""

    a: int
    b: int

    def other(self, entity: int) -> int:
        """The entity of the pair that is not ``entity``."""
        return self.b if entity == self.a else self.a


class CollisionStay(CollisionEnter):
    """Entities ``a < b`` overlapped in the last frame and still do."""


class CollisionExit(CollisionEnter):
    """Entities ``a < b`` overlapped in the last frame and no longer do (also when one of them
    lost its collider or was deleted)."""


def _radius(value: float, entity: int | None) -> np.float32:
    who = "Collider" if entity is None else f"entity {entity}: Collider"
    try:
        radius = float(value)
    except (TypeError, ValueError):
        raise ColliderError(f"{who} radius {value!r}: expected a number") from None
    if not (np.isfinite(radius) and radius >= 0):
        raise ColliderError(f"{who} radius {radius!r}: expected a finite number >= 0")
    return np.float32(radius)


def _bits(value: int, field: str, entity: int | None) -> int:
    if not isinstance(value, (int, np.integer)) or not 0 <= int(value) <= ALL:
        who = "Collider" if entity is None else f"entity {entity}: Collider"
        raise ColliderError(f"{who} {field} {value!r}: expected an int of 32 bits (0..{ALL})")
    return int(value)


class Collider(TableRow):
    """Component: a sphere that collides, placed by the entity's Transform or followed table.

    ``radius`` and ``center`` (local, in the entity's space) default to the bounding sphere of
    ``model`` or, without one, of the model of the entity's render ``GraphicsObject``.
    ``layer``: the bits this collider is on; ``mask``: the layers it collides with. Two
    colliders collide when each one's layer meets the other's mask. Values read back as
    copies; assign to change them.
    """

    def __init__(
        self,
        radius: float | None = None,
        *,
        center: Sequence[float] | None = None,
        model: Any = None,
        layer: int = 1,
        mask: int = ALL,
    ) -> None:
        self.model = model
        self._values: dict[str, Any] = {
            "local_radius": radius,
            "center": None if center is None else np.asarray(center, np.float32),
            "layer": _bits(layer, "layer", None),
            "mask": _bits(mask, "mask", None),
        }
        if self._values["center"] is not None and self._values["center"].shape != (3,):
            raise ColliderError(f"Collider center {center!r}: expected 3 numbers")

    def _get(self, column: str) -> Any:
        value = self._live(column)  # own values are as given (None, a number, an array)
        return value if self._store is None else value.copy()

    @property
    def radius(self) -> float | None:
        """The local radius (None until bound when it comes from a model)."""
        value = self._get("local_radius")
        return None if value is None else float(value)

    @radius.setter
    def radius(self, value: float) -> None:
        self._set("local_radius", _radius(value, self.entity))

    @property
    def center(self) -> np.ndarray | None:
        """The local centre (copy)."""
        value = self._get("center")
        return None if value is None else np.array(value, np.float32)

    @center.setter
    def center(self, value: Sequence[float]) -> None:
        centre = np.asarray(value, np.float32)
        if centre.shape != (3,) or not np.all(np.isfinite(centre)):
            raise ColliderError(f"entity {self.entity}: Collider center {value!r}: expected 3 "
                                "finite numbers")
        self._set("center", centre)

    @property
    def layer(self) -> int:
        return int(self._get("layer"))

    @layer.setter
    def layer(self, value: int) -> None:
        self._set("layer", _bits(value, "layer", self.entity))

    @property
    def mask(self) -> int:
        return int(self._get("mask"))

    @mask.setter
    def mask(self, value: int) -> None:
        self._set("mask", _bits(value, "mask", self.entity))

    @property
    def world_sphere(self) -> tuple[np.ndarray, float]:
        """The world centre and radius of the last COLLISION stage."""
        if self._store is None:
            raise ColliderError("this Collider is not on an entity of an App yet")
        table = self._store.table
        row = table.row(self.entity)
        return table.position[row].copy(), float(table.radius[row])

    def overlapping(self) -> np.ndarray:
        """The entities this collider overlaps now (as of the last COLLISION stage)."""
        if self._store is None:
            raise ColliderError("this Collider is not on an entity of an App yet")
        return self._store.overlapping(self.entity)


class Collisions(Store):
    """Resource: every collider of the App's world, tested once per frame in COLLISION.

    ``pairs``: the overlapping entity pairs ``(P, 2)``, ``a < b``, sorted; ``tests``: sphere
    tests of the last frame; ``stay_events``: send ``CollisionStay`` for every pair each frame
    (turn off where thousands of contacts make the events cost).
    """

    kind = Collider

    def __init__(self, app: App, *, stay_events: bool = True) -> None:
        super().__init__(app.world)
        self.app = app
        self.table = Table(app.arena, COLLIDER_COLUMNS, name="collision")
        self.stay_events = stay_events
        self.pairs = np.zeros((0, 2), np.int64)
        self.tests = 0
        self.broadphase = Broadphase()
        self.hierarchy = Hierarchy(np.zeros(0, np.int64))
        self._keys = np.zeros(0, np.int64)  # pair keys a << 32 | b, sorted
        self._follow: list[tuple[Table, str]] = []
        # (source table, its column or None for Transforms, our rows or None for all, their
        # rows), looked up again when a table's rows change (``_sources_key``)
        self._sources: list[tuple[Table, str | None, np.ndarray | None, np.ndarray]] = []
        self._sources_key: tuple[int | None, ...] = ()
        self._sources_dirty = True
        self._hierarchy_dirty = True
        self._rays: RayIndex | None = None
        self._snapshot = (np.zeros((0, 3), np.float32), np.zeros(0, np.float32),
                          np.zeros(0, np.uint32), np.zeros(0, np.int64))

    def follow(self, table: Table, column: str = "position") -> None:
        """Place the colliders of the entities in ``table`` at its ``column`` (3 floats)."""
        shape, dtype = table.columns.get(column, (None, None))
        if shape != (3,) or dtype.kind != "f":
            raise ColliderError(f"Collisions.follow: table {table.name!r} has no column "
                                f"{column!r} of 3 floats (it has {list(table.columns)})")
        self._follow.append((table, column))
        self._sources_dirty = True

    # the world ----------------------------------------------------------------------------

    def sync(self) -> bool:
        """Bind Collider components added to the world, unbind those removed."""
        changed = super().sync()
        if changed:
            self._sources_dirty = self._hierarchy_dirty = True
        return changed

    def bind(self, entity: int, collider: Collider) -> None:
        try:
            super().bind(entity, collider)
        except ValueError as exc:
            if isinstance(exc, ColliderError):
                raise
            raise ColliderError(str(exc)) from None

    def row_values(self, entity: int, collider: Collider) -> dict[str, Any]:
        """The collider's values, its radius (and centre) from its model when not given."""
        values = dict(collider._values)
        if values["local_radius"] is None:  # the model's sphere (the centre too, unless given)
            model = collider.model if collider.model is not None else self._graphics_model(entity)
            if model is None:
                raise ColliderError(
                    f"entity {entity}: Collider() has no radius, and no model (give radius= "
                    "or model=, or give the entity a GraphicsObject)")
            centre, values["local_radius"] = model_sphere(model)
            if values["center"] is None:
                values["center"] = centre
        if values["center"] is None:
            values["center"] = np.zeros(3, np.float32)
        values["local_radius"] = _radius(values["local_radius"], entity)
        if not np.all(np.isfinite(values["center"])):
            raise ColliderError(f"entity {entity}: Collider center {values['center'].tolist()}:"
                                " expected finite numbers")
        return values

    @staticmethod
    def _graphics_model(entity: int) -> Any:
        graphics = _render.GraphicsObject
        found = None if graphics is None else esper.try_component(entity, graphics)
        return None if found is None else found.model

    def _place(self, transforms: Any) -> None:
        """Compute every collider's world sphere from its source."""
        table = self.table
        followed = [source for source, _ in self._follow]
        key = (table.generation, *(t.generation for t in followed),
               None if transforms is None else transforms.table.generation)
        if self._sources_dirty or key != self._sources_key:  # rows moved, or joined a table
            self._assign_sources(transforms)
            self._sources_key = key
        for source, column, ours, theirs in self._sources:
            rows = slice(None) if ours is None else ours
            centre = table.center if ours is None else take(table.center, ours)
            if column is None:  # a Transform: its world matrix
                world = take(source.world, theirs)
                basis = world[:, :3, :3]
                table.position[rows] = np.einsum("nij,nj->ni", basis, centre) + world[:, :3, 3]
                scale = np.sqrt(np.einsum("nij,nij->nj", basis, basis)).max(axis=1)
                table.radius[rows] = table.local_radius[rows] * scale
            else:
                table.position[rows] = take(source.column(column), theirs) + centre
                table.radius[rows] = table.local_radius[rows]
        self._check_values()

    def _assign_sources(self, transforms: Any) -> None:
        """Which source places each collider: its Transform first, else a followed table."""
        entities = self.table.entities
        unplaced = np.ones(len(entities), bool)
        self._sources = []
        candidates = [] if transforms is None else [(transforms.table, None)]
        for source, column in [*candidates, *self._follow]:
            rows = source.rows_of(entities)
            ours = np.flatnonzero(unplaced & (rows >= 0))
            unplaced[ours] = False
            if len(ours):  # ours None: every row, in order (the common case: no scatter)
                whole = len(ours) == len(entities)
                self._sources.append((source, column, None if whole else ours, rows[ours]))
        if unplaced.any():
            entity = int(entities[np.flatnonzero(unplaced)[0]])
            followed = ", ".join(repr(t.name) for t, _ in self._follow) or "none"
            render = "" if transforms is not None else " (the render plugin is not in the App)"
            raise ColliderError(
                f"entity {entity}: its Collider has no position: give the entity a Transform"
                f"{render} or a row in a table that Collisions.follow() names (followed: "
                f"{followed})")
        self._sources_dirty = False

    def _check_values(self) -> None:
        table = self.table
        radius = table.local_radius
        if not (np.isfinite(radius).all() and radius.min(initial=0) >= 0):
            row = int(np.flatnonzero(~(np.isfinite(radius) & (radius >= 0)))[0])
            raise ColliderError(f"entity {int(table.entities[row])}: Collider radius "
                                f"{float(radius[row])!r}: expected a finite number >= 0")
        if not np.isfinite(table.position).all():
            row = int(np.flatnonzero(~np.isfinite(table.position).all(axis=1))[0])
            raise ColliderError(f"entity {int(table.entities[row])}: collider centre "
                                f"{table.position[row].tolist()}: expected finite numbers (from "
                                "its Transform or followed table)")
        if not np.isfinite(table.radius).all():  # a finite radius times a huge scale
            row = int(np.flatnonzero(~np.isfinite(table.radius))[0])
            raise ColliderError(f"entity {int(table.entities[row])}: collider radius in the "
                                f"world {float(table.radius[row])!r} (its radius "
                                f"{float(radius[row])!r} times its Transform's scale): expected "
                                "a finite float32")

    # the frame ----------------------------------------------------------------------------

    def update(self) -> None:
        """The COLLISION stage: place every sphere, find the overlapping pairs, send events."""
        self.sync()
        transforms = _render.transforms(self.app)
        if transforms is not None:
            self.observe(transforms)
            if esper.get_components(Collider, _render.Transform):
                transforms.update(1.0)  # world matrices of the latest step (render draws
                # between the last two steps, and computes them again)
        self._place(transforms)
        if self._hierarchy_dirty:
            self.hierarchy = Hierarchy(self._parents(transforms))
            self._hierarchy_dirty = False
        table, tree = self.table, self.hierarchy
        rows = tree.rows
        if tree.flat:
            own = Spheres(table.position, table.radius, table.layer, table.mask)
        else:
            own = Spheres(table.position[rows], table.radius[rows], table.layer[rows],
                          table.mask[rows])
        i, j = tree.pairs(own, self.broadphase)
        self.tests = tree.tests
        a, b = table.entities[rows[i]], table.entities[rows[j]]
        keys = np.sort((np.minimum(a, b) << 32) | np.maximum(a, b))
        self._send_events(keys)
        self._snapshot = (table.position.copy(), table.radius.copy(), table.layer.copy(),
                          table.entities.copy())
        self._rays = None

    def observe(self, transforms: Any) -> None:
        """Note a change of the Transform hierarchy before the render plugin's update clears
        the flag that tells it (called here and just before the render system)."""
        if transforms.hierarchy_changed:
            self._hierarchy_dirty = True

    def _parents(self, transforms: Any) -> np.ndarray:
        """Per table row, the row of the collider of the nearest ancestor Transform with one."""
        parents = np.full(len(self.table), -1, np.int64)
        if transforms is None:
            return parents
        rows = {int(e): row for row, e in enumerate(self.table.entities)}
        for entity, (_, transform) in esper.get_components(Collider, _render.Transform):
            node = transform.parent
            while node is not None:
                row = rows.get(node.entity)
                if row is not None:
                    parents[rows[entity]] = row
                    break
                node = node.parent
        return parents

    def _send_events(self, keys: np.ndarray) -> None:
        previous, self._keys = self._keys, keys
        self.pairs = np.stack([keys >> 32, keys & 0xFFFFFFFF], axis=1)
        was = _among(keys, previous)
        send = self.app.send
        for kind, found in (
            (CollisionExit, previous[~_among(previous, keys)]),
            (CollisionEnter, keys[~was]),
            (CollisionStay, keys[was] if self.stay_events else keys[:0]),
        ):
            for a, b in zip((found >> 32).tolist(), (found & 0xFFFFFFFF).tolist(), strict=True):
                send(kind(a, b))

    # queries ------------------------------------------------------------------------------

    def overlapping(self, entity: int) -> np.ndarray:
        """The entities ``entity``'s collider overlaps (as of the last COLLISION stage)."""
        if entity not in self.bound:
            raise ColliderError(f"entity {entity} has no Collider in this App")
        a, b = self.pairs[:, 0], self.pairs[:, 1]
        return np.concatenate([b[a == entity], a[b == entity]])

    def raycast(
        self, origin: Sequence[float], direction: Sequence[float],
        max_distance: float = np.inf, *, mask: int = ALL,
    ) -> RayHit | None:
        """The nearest collider the ray enters within ``max_distance``, or None."""
        return self.raycast_many([origin], [direction], max_distance, mask=mask)[0]

    def raycast_many(
        self, origins: Any, directions: Any, max_distance: Any = np.inf, *, mask: int = ALL,
    ) -> RayHits:
        """Many rays at once: ``origins`` and ``directions`` ``(R, 3)``, ``max_distance`` one
        number or one per ray. Only colliders whose layer meets ``mask`` are hit."""
        o, d, limit = _rays(origins, directions, max_distance)
        centres, radii, layers, entities = self._snapshot
        if self._rays is None:
            self._rays = RayIndex(centres, radii)
        allowed = None if mask == ALL else (layers & _bits(mask, "ray mask", None)) != 0
        index, distance = self._rays.cast(o, d, limit, allowed)
        hit = index >= 0
        point = np.full((len(o), 3), np.nan)
        point[hit] = o[hit] + d[hit] * distance[hit, None]
        return RayHits(np.where(hit, entities[np.maximum(index, 0)], -1), distance, point)


def _rays(origins: Any, directions: Any, max_distance: Any) -> tuple[np.ndarray, ...]:
    o = np.asarray(origins, np.float64)
    d = np.asarray(directions, np.float64)
    if o.ndim != 2 or o.shape[1] != 3 or d.shape != o.shape:
        raise ColliderError(f"ray cast: origins {o.shape} and directions {d.shape}: expected "
                            "two (R, 3) arrays")
    far = ~(np.abs(o) <= _FLOAT32_MAX).all(axis=1)  # also NaN
    if far.any():
        ray = int(np.flatnonzero(far)[0])
        raise ColliderError(f"ray {ray}: origin {o[ray].tolist()}: expected finite numbers "
                            f"within float32's range (|x| <= {_FLOAT32_MAX:.6g}), as collider "
                            "positions are")
    largest = np.abs(d).max(axis=1)  # scaled first: 1e300 and 1e-320 have unit directions
    bad = ~(np.isfinite(largest) & (largest > 0))
    if bad.any():
        ray = int(np.flatnonzero(bad)[0])
        raise ColliderError(f"ray {ray}: direction {d[ray].tolist()}: expected finite numbers, "
                            "not all 0")
    d = d / largest[:, None]
    length = np.linalg.norm(d, axis=1)
    limit = np.broadcast_to(np.asarray(max_distance, np.float64), (len(o),))
    if np.isnan(limit).any() or (limit < 0).any():
        raise ColliderError(f"ray cast: max_distance {max_distance!r}: expected numbers >= 0")
    return o, d / length[:, None], limit


def _among(values: np.ndarray, sorted_keys: np.ndarray) -> np.ndarray:
    """Whether each of ``values`` is in ``sorted_keys``."""
    if not len(sorted_keys):
        return np.zeros(len(values), bool)
    at = np.minimum(np.searchsorted(sorted_keys, values), len(sorted_keys) - 1)
    return sorted_keys[at] == values
