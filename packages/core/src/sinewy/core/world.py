"""Queries of the esper world in use, behind ``App.query``, ``single``, ``get``,
``entities`` and ``App.despawn`` with its hierarchy walk (call them inside
``app.use_world()``; the App does)."""

from __future__ import annotations

import itertools
from collections.abc import Iterable
from contextlib import suppress
from typing import Any

import esper
from sinewy.core.columns import Table
from sinewy.core.tree import TreeNode

MISSING: Any = object()
"""No default given: a missing component is an error."""


def query(kinds: tuple[type, ...]) -> list[Any]:
    """``[(entity, a)]`` for one type, ``[(entity, (a, b))]`` for several (a new list)."""
    if not kinds:
        raise TypeError("App.query: name at least one component type")
    if len(kinds) == 1:
        return list(esper.get_component(kinds[0]))
    return list(esper.get_components(*kinds))


def entities() -> list[int]:
    """Every entity of the world."""
    return list(esper.get_entities())


def single(kind: type, default: Any = MISSING) -> Any:
    """``(entity, component)`` of the one entity with ``kind``, else ``default`` or an error."""
    found = query((kind,))
    if len(found) == 1:
        return found[0]
    if not found and default is not MISSING:
        return default
    some = f" ({', '.join(str(e) for e, _ in found[:5])})" if found else ""
    raise LookupError(
        f"App.single({kind.__name__}): expected one entity with it, found {len(found)}{some}"
    )


def get(entity: int, kind: type, default: Any = MISSING) -> Any:
    """``entity``'s ``kind`` component, else ``default`` or a ``KeyError``."""
    found = esper.try_component(entity, kind) if esper.entity_exists(entity) else None
    if found is not None:
        return found
    if default is not MISSING:
        return default
    raise KeyError(f"App.get: entity {entity} has no {kind.__name__} component")


def descendants(entity: int) -> list[int]:
    """The entities of the tree nodes below ``entity``'s ``TreeNode`` components (found by
    the node's ``entity`` where a store set it, else by looking through the world)."""
    if not esper.entity_exists(entity):
        return []
    nodes = [node for component in esper.components_for_entity(entity)
             if isinstance(component, TreeNode)
             for node in itertools.islice(component.walk(), 1, None)]
    found: list[int] = []
    owners: dict[int, int] | None = None  # id(component) -> entity, for nodes not bound yet
    for node in nodes:
        owner = getattr(node, "entity", None)
        if owner is None:
            if owners is None:
                owners = {id(c): e for e in esper.get_entities()
                          for c in esper.components_for_entity(e)}
            owner = owners.get(id(node))
        if owner is not None and owner != entity and owner not in found:
            found.append(owner)
    return found


def despawn(entity: int, tables: Iterable[Table]) -> None:
    """Delete ``entity`` and its ``descendants`` from the world and from ``tables`` (also when
    esper already deleted them); ``KeyError`` when neither has ``entity``."""
    tables = list(tables)
    below = descendants(entity)
    _delete(entity, tables)
    for child in below:
        with suppress(KeyError):  # despawned already (a node shared by two entities' trees)
            _delete(child, tables)


def _delete(entity: int, tables: list[Table]) -> None:
    found = True
    try:
        esper.components_for_entity(entity)
    except KeyError:
        found = False
    else:  # deferred (a no-op if esper.delete_entity already was), then done now
        esper.delete_entity(entity)
        esper.clear_dead_entities()
    for table in tables:
        if entity in table:
            table.remove(entity)
            found = True
    if not found:
        raise KeyError(f"App.despawn: no entity {entity} in the world or any table")
