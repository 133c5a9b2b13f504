"""Static triangle meshes in an App: the ``MeshCollider`` component and the ``MeshColliders``
resource that, each COLLISION stage after the sphere pass, finds the sphere colliders and the
``CapsuleCollider`` / ``BoxCollider`` shapes touching each mesh (depth and normal) and sends
the same ``CollisionEnter`` / ``CollisionStay`` / ``CollisionExit`` events as sphere pairs; and
ray casts over spheres and meshes together. Capsule and box colliders are in world space and
the game places them (a character's capsule from its ``CharacterControllers.segments()``).

A mesh collider's triangles are in world space (a level does not move): build its
``TriangleMesh`` once, from arrays or an asset's ``CollisionMesh`` placed by its node. A trigger
reports contacts and events but does not block: ray casts skip it unless asked.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import esper
import numpy as np
from sinewy.collision.colliders import (
    ALL,
    ColliderError,
    CollisionEnter,
    CollisionExit,
    Collisions,
    CollisionStay,
    _among,
    _bits,
    _rays,
)
from sinewy.collision.mesh import TriangleMesh

if TYPE_CHECKING:
    from sinewy.core.app import App


class MeshCollider:
    """Component: a static ``TriangleMesh`` that collides; ``layer`` and ``mask`` as a
    ``Collider``'s; ``trigger``: reports without blocking."""

    def __init__(self, mesh: TriangleMesh, *, layer: int = 1, mask: int = ALL,
                 trigger: bool = False) -> None:
        if not isinstance(mesh, TriangleMesh):
            raise ColliderError(f"MeshCollider mesh: expected a TriangleMesh, got "
                                f"{type(mesh).__name__}")
        self.mesh = mesh
        self.layer = _bits(layer, "layer", None)
        self.mask = _bits(mask, "mask", None)
        self.trigger = bool(trigger)


def _vector(value: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
    array = np.asarray(value, np.float64)
    if array.shape != shape or not np.isfinite(array).all():
        raise ColliderError(f"{what} {value!r}: expected finite numbers of shape {shape}")
    return array


class CapsuleCollider:
    """Component: a world-space capsule (segment ``start..end``, ``radius``) that collides
    with mesh colliders; assign ``start`` and ``end`` to move it."""

    def __init__(self, start: Any, end: Any, radius: float, *, layer: int = 1,
                 mask: int = ALL) -> None:
        self.start = _vector(start, (3,), "CapsuleCollider start")
        self.end = _vector(end, (3,), "CapsuleCollider end")
        self.radius = float(_vector(radius, (), "CapsuleCollider radius"))
        if self.radius < 0:
            raise ColliderError(f"CapsuleCollider radius {radius!r}: expected >= 0")
        self.layer = _bits(layer, "layer", None)
        self.mask = _bits(mask, "mask", None)


class BoxCollider:
    """Component: a world-space oriented box (``centre``, ``rotation`` whose columns are its
    axes, ``half_extents``) that collides with mesh colliders."""

    def __init__(self, centre: Any, half_extents: Any, rotation: Any = None, *,
                 layer: int = 1, mask: int = ALL) -> None:
        self.centre = _vector(centre, (3,), "BoxCollider centre")
        self.half_extents = _vector(half_extents, (3,), "BoxCollider half_extents")
        self.rotation = np.eye(3) if rotation is None else _vector(rotation, (3, 3),
                                                                   "BoxCollider rotation")
        self.layer = _bits(layer, "layer", None)
        self.mask = _bits(mask, "mask", None)


@dataclass(frozen=True)
class WorldHits:
    """Ray casts over spheres and meshes: per ray the nearest ``entity`` (-1), ``distance``
    (inf), ``point`` and ``normal`` (NaN), and ``triangle`` (-1 for a sphere or none)."""

    entity: np.ndarray
    distance: np.ndarray
    point: np.ndarray
    normal: np.ndarray
    triangle: np.ndarray

    @property
    def hit(self) -> np.ndarray:
        return self.entity >= 0


class MeshColliders:
    """Resource: shape-against-mesh contacts of the last COLLISION stage. ``pairs`` ``(P, 2)``
    (sphere, capsule or box entity, mesh entity), and per pair the deepest contact's ``depth``,
    ``normal`` (from the mesh towards the shape), ``point`` (on the mesh) and ``triangle``."""

    def __init__(self, app: App) -> None:
        self.app = app
        self.pairs = np.zeros((0, 2), np.int64)
        self.depth = np.zeros(0)
        self.normal = np.zeros((0, 3))
        self.point = np.zeros((0, 3))
        self.triangle = np.zeros(0, np.int64)
        self._keys = np.zeros(0, np.int64)

    def colliders(self) -> list[tuple[int, MeshCollider]]:
        with self.app.use_world():
            return sorted(esper.get_component(MeshCollider), key=lambda pair: pair[0])

    def _shapes(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, Any]]:
        """Per kind of shape: its entities, layers, masks and ``contacts(mesh, rows)``."""
        table = self.app.resource(Collisions).table
        groups = [(table.entities, table.layer, table.mask,
                   lambda mesh, rows: mesh.sphere_contacts(table.position[rows],
                                                           table.radius[rows]))]
        with self.app.use_world():
            capsules = sorted(esper.get_component(CapsuleCollider), key=lambda pair: pair[0])
            boxes = sorted(esper.get_component(BoxCollider), key=lambda pair: pair[0])
        if capsules:
            c = [shape for _, shape in capsules]
            p, q = np.array([s.start for s in c]), np.array([s.end for s in c])
            r = np.array([s.radius for s in c])
            groups.append((*_bits_of(capsules), lambda mesh, rows: mesh.capsule_contacts(
                p[rows], q[rows], r[rows])))
        if boxes:
            b = [shape for _, shape in boxes]
            centre, half = np.array([s.centre for s in b]), np.array([s.half_extents for s in b])
            rotation = np.array([s.rotation for s in b])
            groups.append((*_bits_of(boxes), lambda mesh, rows: mesh.box_contacts(
                centre[rows], rotation[rows], half[rows])))
        return groups

    def update(self) -> None:
        """COLLISION, after the sphere pass: every shape against every mesh."""
        groups = self._shapes()
        found = []
        for entity, collider in self.colliders():
            for entities, layers, masks, contacts_of in groups:
                meets = ((layers & collider.mask) != 0) & ((collider.layer & masks) != 0)
                rows = np.flatnonzero(meets)
                contacts = contacts_of(collider.mesh, rows)
                if not len(contacts):
                    continue
                order = np.lexsort((-contacts.depth, contacts.shape))  # deepest first
                lead = order[np.r_[True, np.diff(contacts.shape[order]) != 0]]
                found.append((entities[rows[contacts.shape[lead]]], np.full(len(lead), entity),
                              contacts.depth[lead], contacts.normal[lead], contacts.point[lead],
                              contacts.triangle[lead]))
        if found:
            a, b, depth, normal, point, tri = (np.concatenate(part)
                                               for part in zip(*found, strict=True))
        else:
            a = b = tri = np.zeros(0, np.int64)
            depth, normal, point = np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3))
        keys = (np.minimum(a, b) << 32) | np.maximum(a, b)
        order = np.argsort(keys, kind="stable")
        self.pairs = np.stack([a[order], b[order]], axis=1)
        self.depth, self.normal, self.triangle = depth[order], normal[order], tri[order]
        self.point = point[order]
        self._send(keys[order], self.app.resource(Collisions).stay_events)

    def _send(self, keys: np.ndarray, stay: bool) -> None:
        previous, self._keys = self._keys, keys
        was = _among(keys, previous)
        for kind, chosen in ((CollisionExit, previous[~_among(previous, keys)]),
                             (CollisionEnter, keys[~was]),
                             (CollisionStay, keys[was] if stay else keys[:0])):
            for a, b in zip((chosen >> 32).tolist(), (chosen & 0xFFFFFFFF).tolist(),
                            strict=True):
                self.app.send(kind(a, b))

    def raycast_many(self, origins: Any, directions: Any, max_distance: Any = np.inf, *,
                     mask: int = ALL, triggers: bool = False) -> WorldHits:
        """The nearest sphere collider or mesh each ray meets (spheres as ``Collisions``
        casts them, as of the last COLLISION stage); meshes whose layer meets ``mask``,
        triggers only with ``triggers=True``."""
        o, d, limit = _rays(origins, directions, max_distance)
        spheres = self.app.resource(Collisions).raycast_many(o, d, limit, mask=mask)
        entity, distance = spheres.entity.copy(), spheres.distance.copy()
        point = spheres.point.copy()
        with np.errstate(invalid="ignore"):
            normal = point - self._sphere_centres(entity)
            normal /= np.linalg.norm(normal, axis=1)[:, None]
        triangle = np.full(len(o), -1, np.int64)
        for owner, collider in self.colliders():
            if (collider.trigger and not triggers) or not collider.layer & mask:
                continue
            hits = collider.mesh.raycast(o, d, np.minimum(distance, limit))
            closer = hits.hit & (hits.distance < distance)
            entity[closer], distance[closer] = owner, hits.distance[closer]
            point[closer], normal[closer] = hits.point[closer], hits.normal[closer]
            triangle[closer] = hits.triangle[closer]
        return WorldHits(entity, distance, point, normal, triangle)

    def _sphere_centres(self, entity: np.ndarray) -> np.ndarray:
        centres, _, _, entities = self.app.resource(Collisions)._snapshot
        centre = np.full((len(entity), 3), np.nan)
        hit = entity >= 0
        if hit.any():
            order = np.argsort(entities)
            rows = order[np.searchsorted(entities[order], entity[hit])]
            centre[hit] = centres[rows]
        return centre


def _bits_of(shapes: list[tuple[int, Any]]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The entities, layers and masks of (entity, component) pairs."""
    return (np.array([e for e, _ in shapes], np.int64),
            np.array([s.layer for _, s in shapes], np.uint32),
            np.array([s.mask for _, s in shapes], np.uint32))


def mesh_collision_system(app: App) -> None:
    """COLLISION (late): sphere, capsule and box colliders against mesh colliders, and their
    events."""
    app.resource(MeshColliders).update()
