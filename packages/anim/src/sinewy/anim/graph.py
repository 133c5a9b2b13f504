"""Animation graphs: what a character plays, defined once and shared by any number of players.

A graph is a tree of immutable nodes (Godot's AnimationTree and Bevy's AnimationGraph are the
models): ``ClipNode`` (a clip with its speed and loop, optionally additive against a reference
frame), ``Blend`` (N inputs with weights), ``BlendSpace1D``/``BlendSpace2D`` (inputs placed at
parameter values, their clips in one sync group), ``Add`` (an additive input on a base, with a
mask), ``Layer`` (an input over a base with a mask) and ``StateMachine`` (states with
crossfading transitions on parameter conditions or at the end of a state's clip). Wherever a
node is expected a clip name will do. Weights may name a parameter. ``GraphPlayer`` plays a
graph on many characters at once; ``load_graph`` reads one from TOML (docs/anim.md).

    graph = Graph(BlendSpace1D("speed", [(0, "Idle"), (1.5, "Walk"), (4, "Run")]),
                  parameters={"speed": 0.0})
"""

from __future__ import annotations

import math
import operator
import re
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field

from sinewy.core.assets import Clip
from sinewy.core.tracks import DecodedClip

Weight = float | str  # a number, or the name of a parameter


@dataclass(frozen=True)
class ClipNode:
    """A clip (a name, ``Clip`` or ``DecodedClip``) at ``speed`` times the character's speed,
    looping or holding its last frame. ``sync`` names a sync group (its clips share one phase).
    With ``additive`` it gives its delta against ``reference`` (a clip; default itself) at
    ``reference_time`` s, as three.js's ``makeClipAdditive``."""

    clip: str | Clip | DecodedClip
    speed: float = 1.0
    loop: bool = True
    sync: str | None = None
    additive: bool = False
    reference: str | Clip | DecodedClip | None = None
    reference_time: float = 0.0

    def __post_init__(self) -> None:
        for name in ("speed", "reference_time"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or \
                    not math.isfinite(value):
                raise ValueError(f"clip {self.clip!r}: {name} {value!r}: expected a number")
        for name in ("loop", "additive"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"clip {self.clip!r}: {name}: expected true or false")
        if not isinstance(self.clip, str | Clip | DecodedClip):
            raise ValueError(f"clip {self.clip!r}: expected a clip name")


@dataclass(frozen=True)
class Blend:
    """``inputs`` blended by ``weights`` (one each), normalised per character."""

    inputs: tuple[Node, ...]
    weights: tuple[Weight, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "inputs", tuple(map(as_node, self.inputs)))
        object.__setattr__(self, "weights", tuple(self.weights))
        if len(self.inputs) != len(self.weights) or not self.inputs:
            raise ValueError(f"Blend: {len(self.inputs)} inputs and {len(self.weights)} "
                             "weights: expected one weight per input, at least one input")


@dataclass(frozen=True)
class BlendSpace1D:
    """Inputs at values of ``parameter``: the two around its value blend linearly (clamped at
    the ends). With ``sync`` the clips directly inside share one phase."""

    parameter: str
    points: tuple[tuple[float, Node], ...]
    sync: bool = True

    def __post_init__(self) -> None:
        points = tuple(sorted(((float(x), as_node(n)) for x, n in self.points),
                              key=lambda p: p[0]))
        if not points or len({x for x, _ in points}) != len(points):
            raise ValueError(f"BlendSpace1D {self.parameter!r}: expected points at distinct "
                             "values")
        object.__setattr__(self, "points", points)


@dataclass(frozen=True)
class BlendSpace2D:
    """Inputs at points of the plane of two parameters, weighted by gradient-band
    interpolation (exactly one input at its own point; weights sum to 1)."""

    parameters: tuple[str, str]
    points: tuple[tuple[tuple[float, float], Node], ...]
    sync: bool = True

    def __post_init__(self) -> None:
        points = tuple(((float(p[0]), float(p[1])), as_node(n)) for p, n in self.points)
        if len({p for p, _ in points}) != len(points) or not points:
            raise ValueError(f"BlendSpace2D {self.parameters!r}: expected distinct points")
        object.__setattr__(self, "points", points)
        object.__setattr__(self, "parameters", tuple(self.parameters))


@dataclass(frozen=True)
class Mask:
    """Nodes ``include`` and their subtrees, less ``exclude`` and theirs (by node name), then
    per-joint ``weights`` (``{node: weight}``, each over the node's subtree, deeper nodes
    last): ``Mask(("Spine",), weights={"Spine": 0.3, "Spine1": 0.7})`` fades a layer in."""

    include: tuple[str, ...]
    exclude: tuple[str, ...] = ()
    weights: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        for name in ("include", "exclude"):
            value = getattr(self, name)
            object.__setattr__(self, name, (value,) if isinstance(value, str) else tuple(value))
        items = self.weights.items() if isinstance(self.weights, Mapping) else self.weights
        weights = tuple((str(node), float(w)) for node, w in items)
        if any(not 0.0 <= w <= 1.0 for _, w in weights):
            raise ValueError(f"Mask: weights {dict(weights)}: expected weights in 0..1")
        object.__setattr__(self, "weights", weights)


@dataclass(frozen=True)
class Add:
    """``base`` plus the additive ``delta`` (a node giving a delta) by ``weight``, on the
    nodes of ``mask`` (all when None)."""

    base: Node
    delta: Node
    weight: Weight = 1.0
    mask: Mask | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "base", as_node(self.base))
        object.__setattr__(self, "delta", as_node(self.delta))


@dataclass(frozen=True)
class Layer:
    """``over`` replacing ``base`` by ``weight`` on the nodes of ``mask`` (all when None)."""

    base: Node
    over: Node
    weight: Weight = 1.0
    mask: Mask | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "base", as_node(self.base))
        object.__setattr__(self, "over", as_node(self.over))


@dataclass(frozen=True)
class Transition:
    """From state ``source`` (``"*"``: any other) to ``target`` over ``duration`` s, when every
    condition of ``when`` holds (``"speed > 1.5"``, ``"jump"``: non-zero, ``"not jump"``) and,
    with ``at_end``, when the source state's longest clip reaches its end."""

    source: str
    target: str
    duration: float = 0.2
    when: tuple[str, ...] = ()
    at_end: bool = False

    def __post_init__(self) -> None:
        when = (self.when,) if isinstance(self.when, str) else tuple(self.when)
        for condition in when:
            parse_condition(condition)
        object.__setattr__(self, "when", when)
        if not self.duration >= 0:
            raise ValueError(f"Transition {self.source}->{self.target}: duration "
                             f"{self.duration!r}: expected seconds >= 0")


@dataclass(frozen=True)
class StateMachine:
    """Named ``states`` (nodes), the first (or ``start``) playing first; ``transitions`` are
    tried in order while no crossfade is under way."""

    states: tuple[tuple[str, Node], ...]
    transitions: tuple[Transition, ...] = ()
    start: str | None = None

    def __post_init__(self) -> None:
        items = self.states.items() if isinstance(self.states, Mapping) else self.states
        states = tuple((str(name), as_node(node)) for name, node in items)
        names = [name for name, _ in states]
        if not states or len(set(names)) != len(names):
            raise ValueError("StateMachine: expected states with distinct names")
        for t in self.transitions:
            for end, any_state in ((t.source, True), (t.target, False)):
                if end not in names and not (any_state and end == "*"):
                    raise ValueError(f"StateMachine: transition {t.source}->{t.target}: no "
                                     f"state {end!r} (states: {', '.join(names)})")
        if self.start is not None and self.start not in names:
            raise ValueError(f"StateMachine: start {self.start!r} is not a state")
        object.__setattr__(self, "states", states)
        object.__setattr__(self, "transitions", tuple(self.transitions))


Node = ClipNode | Blend | BlendSpace1D | BlendSpace2D | Add | Layer | StateMachine


@dataclass(frozen=True)
class RootMotion:
    """Root motion of node ``node`` (a name): its model-space translation on ``axes`` (of
    "xyz"; y is up) and with ``yaw`` its rotation about y are taken out of the pose and given
    as a per-frame delta (``GraphPlayer.root_delta``)."""

    node: str
    axes: str = "xz"
    yaw: bool = True

    def __post_init__(self) -> None:
        if not self.axes or set(self.axes) - set("xyz"):
            raise ValueError(f"RootMotion: axes {self.axes!r}: expected letters of 'xyz'")


@dataclass(frozen=True)
class Graph:
    """A graph: its ``root`` node, its ``parameters`` with their defaults, named ``events`` on
    clip times (``{clip name: {event: seconds}}``), optional ``root_motion``, and the weight a
    clip needs in the output to send its events (``event_weight``)."""

    root: Node
    parameters: Mapping[str, float] = field(default_factory=dict)
    events: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    root_motion: RootMotion | None = None
    event_weight: float = 0.5

    def __post_init__(self) -> None:
        object.__setattr__(self, "root", as_node(self.root))
        missing = sorted(set(used_parameters(self.root)) - set(self.parameters))
        if missing:
            raise ValueError(f"Graph: parameters {', '.join(missing)} are used but not "
                             "declared (give them defaults in parameters=)")


def as_node(node: Node | str | Clip | DecodedClip) -> Node:
    """A node; a clip or clip name becomes a ``ClipNode``."""
    return ClipNode(node) if isinstance(node, str | Clip | DecodedClip) else node


def children(node: Node) -> Iterator[Node]:
    """The direct inputs of ``node``."""
    if isinstance(node, Blend):
        yield from node.inputs
    elif isinstance(node, BlendSpace1D | BlendSpace2D):
        yield from (n for _, n in node.points)
    elif isinstance(node, Add):
        yield from (node.base, node.delta)
    elif isinstance(node, Layer):
        yield from (node.base, node.over)
    elif isinstance(node, StateMachine):
        yield from (n for _, n in node.states)


def walk(node: Node) -> Iterator[Node]:
    """``node`` and everything under it, depth first."""
    yield node
    for child in children(node):
        yield from walk(child)


def used_parameters(node: Node) -> Iterator[str]:
    """Names of the parameters the nodes under ``node`` read."""
    for n in walk(node):
        if isinstance(n, Blend | Add | Layer):
            weights = n.weights if isinstance(n, Blend) else (n.weight,)
            yield from (w for w in weights if isinstance(w, str))
        elif isinstance(n, BlendSpace1D):
            yield n.parameter
        elif isinstance(n, BlendSpace2D):
            yield from n.parameters
        elif isinstance(n, StateMachine):
            for t in n.transitions:
                yield from (parse_condition(c)[0] for c in t.when)


_OPS: dict[str, Callable] = {"<": operator.lt, "<=": operator.le, ">": operator.gt,
                             ">=": operator.ge, "==": operator.eq, "!=": operator.ne}
_CONDITION = re.compile(r"^\s*(?:(not)\s+)?([A-Za-z_]\w*)\s*(?:(<=|>=|==|!=|<|>)\s*"
                        r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?))?\s*$")


def parse_condition(text: str) -> tuple[str, Callable, float]:
    """``"speed > 1.5"`` as (parameter, comparison, value); ``"jump"`` is ``jump != 0``,
    ``"not jump"`` is ``jump == 0``."""
    found = _CONDITION.match(text) if isinstance(text, str) else None
    if found is None or (found[1] and found[3]):
        raise ValueError(f"condition {text!r}: expected 'PARAMETER OP NUMBER' (OP one of "
                         f"{' '.join(_OPS)}), 'PARAMETER' or 'not PARAMETER'")
    negate, name, op, value = found.groups()
    if op is None:
        return name, operator.eq if negate else operator.ne, 0.0
    return name, _OPS[op], float(value)


def clip_nodes(node: Node) -> Sequence[ClipNode]:
    """Every clip node under ``node``, in depth-first order."""
    return [n for n in walk(node) if isinstance(n, ClipNode)]
