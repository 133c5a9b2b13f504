"""Graphs from TOML files (docs/anim.md, "Graph files"): ``load_graph("hero.graph.toml")``.

``[nodes.NAME]`` tables define nodes by ``type`` (clip, blend, blend1d, blend2d, add, layer,
states); where a node is expected, a string names another node of the file or, failing that,
a clip. ``output`` names the node played. ``[parameters]``, ``[events.CLIP]`` and
``[root_motion]`` give the graph's parameters, clip events and root motion. A file from a user
is checked: a wrong key, type or reference is one ``GraphFileError`` line naming the file and
the field.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from sinewy.core.fileio import read_small, toml_table

from .clips import AnimError
from .graph import (
    Add,
    Blend,
    BlendSpace1D,
    BlendSpace2D,
    ClipNode,
    Graph,
    Layer,
    Mask,
    Node,
    RootMotion,
    StateMachine,
    Transition,
)


class GraphFileError(AnimError):
    """A graph file that cannot be read as a graph (one line: the file, the field, the fault)."""


_FIELDS = {
    "clip": {"clip", "speed", "loop", "sync", "additive", "reference", "reference_time"},
    "blend": {"inputs", "weights"},
    "blend1d": {"parameter", "points", "sync"},
    "blend2d": {"parameters", "points", "sync"},
    "add": {"base", "delta", "weight", "mask"},
    "layer": {"base", "over", "weight", "mask"},
    "states": {"states", "transitions", "start"},
}
_TOP = {"output", "parameters", "events", "root_motion", "nodes", "event_weight"}


def load_graph(path: str | Path) -> Graph:
    """The graph of the TOML file at ``path`` (``GraphFileError`` names what is wrong)."""
    try:
        table = toml_table(read_small(path, "graph file"), path)
    except ValueError as error:
        raise GraphFileError(str(error)) from None
    return graph_from_table(table, str(path))


def graph_from_table(table: dict[str, Any], where: str = "graph") -> Graph:
    """A graph from a parsed TOML table (as ``load_graph`` reads it)."""
    _keys(table, _TOP, where)
    nodes = _get(table, "nodes", dict, where, {})
    built: dict[str, Node] = {}
    making: list[str] = []

    def node(ref: Any, field: str) -> Node:
        if not isinstance(ref, str):
            raise GraphFileError(f"{where}: {field}: expected a node or clip name, got {ref!r}")
        if ref not in nodes:
            return ClipNode(ref)
        if ref in making:
            raise GraphFileError(f"{where}: nodes.{ref}: refers to itself through "
                                 f"{' -> '.join([*making, ref])}")
        if ref not in built:
            making.append(ref)
            built[ref] = _node(nodes[ref], f"{where}: nodes.{ref}", node)
            making.pop()
        return built[ref]

    output = _get(table, "output", str, where)
    try:
        return Graph(
            node(output, "output"),
            parameters={k: _number(v, f"{where}: parameters.{k}")
                        for k, v in _get(table, "parameters", dict, where, {}).items()},
            events={clip: {name: _number(t, f"{where}: events.{clip}.{name}")
                           for name, t in _table(times, f"{where}: events.{clip}").items()}
                    for clip, times in _get(table, "events", dict, where, {}).items()},
            root_motion=_root_motion(table.get("root_motion"), where),
            event_weight=_number(table.get("event_weight", 0.5), f"{where}: event_weight"))
    except ValueError as error:
        raise GraphFileError(f"{where}: {error}") from None


def _node(spec: Any, where: str, node: Callable[[Any, str], Node]) -> Node:
    spec = _table(spec, where)
    kind = spec.get("type")
    if kind not in _FIELDS:
        raise GraphFileError(f"{where}: type {kind!r}: expected one of {', '.join(_FIELDS)}")
    _keys(spec, _FIELDS[kind] | {"type"}, where)
    try:
        if kind == "clip":
            return ClipNode(**{k: v for k, v in spec.items() if k != "type"})
        if kind == "blend":
            inputs = _get(spec, "inputs", list, where)
            return Blend(tuple(node(n, f"{where}.inputs") for n in inputs),
                         tuple(_weight(w, f"{where}.weights")
                               for w in _get(spec, "weights", list, where)))
        if kind in ("blend1d", "blend2d"):
            points = []
            for i, point in enumerate(_get(spec, "points", list, where)):
                if not isinstance(point, list) or len(point) != 2:
                    raise GraphFileError(f"{where}.points[{i}]: expected [value, node]")
                points.append((point[0], node(point[1], f"{where}.points[{i}]")))
            if kind == "blend1d":
                return BlendSpace1D(_get(spec, "parameter", str, where), tuple(points),
                                    spec.get("sync", True))
            return BlendSpace2D(tuple(_get(spec, "parameters", list, where)), tuple(points),
                                spec.get("sync", True))
        if kind in ("add", "layer"):
            top = "delta" if kind == "add" else "over"
            mask = spec.get("mask")
            made = None if mask is None else Mask(**_table(mask, f"{where}.mask"))
            return (Add if kind == "add" else Layer)(
                node(spec.get("base"), f"{where}.base"), node(spec.get(top), f"{where}.{top}"),
                _weight(spec.get("weight", 1.0), f"{where}.weight"), made)
        states = _get(spec, "states", list, where)
        transitions = []
        for i, t in enumerate(_get(spec, "transitions", list, where, [])):
            t = _table(t, f"{where}.transitions[{i}]")
            _keys(t, {"from", "to", "duration", "when", "at_end"}, f"{where}.transitions[{i}]")
            transitions.append(Transition(t.get("from"), t.get("to"), t.get("duration", 0.2),
                                          t.get("when", ()), t.get("at_end", False)))
        return StateMachine(tuple((s, node(s, f"{where}.states")) for s in states),
                            tuple(transitions), spec.get("start"))
    except (TypeError, ValueError) as error:
        raise GraphFileError(f"{where}: {error}") from None


def _root_motion(spec: Any, where: str) -> RootMotion | None:
    if spec is None:
        return None
    spec = _table(spec, f"{where}: root_motion")
    _keys(spec, {"node", "axes", "yaw"}, f"{where}: root_motion")
    return RootMotion(_get(spec, "node", str, f"{where}: root_motion"), spec.get("axes", "xz"),
                      bool(spec.get("yaw", True)))


def _keys(table: dict, allowed: set[str], where: str) -> None:
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise GraphFileError(f"{where}: unknown key {unknown[0]!r} (expected: "
                             f"{', '.join(sorted(allowed))})")


def _get(table: dict, key: str, kind: type, where: str, default: Any = ...) -> Any:
    if key not in table:
        if default is ...:
            raise GraphFileError(f"{where}: {key}: missing")
        return default
    value = table[key]
    if not isinstance(value, kind):
        raise GraphFileError(f"{where}: {key}: expected a {kind.__name__}, got {value!r}")
    return value


def _table(value: Any, where: str) -> dict:
    if not isinstance(value, dict):
        raise GraphFileError(f"{where}: expected a table, got {value!r}")
    return value


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise GraphFileError(f"{where}: expected a number, got {value!r}")
    return float(value)


def _weight(value: Any, where: str) -> float | str:
    return value if isinstance(value, str) else _number(value, where)
