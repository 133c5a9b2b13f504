"""``GraphPlayer``: one graph played on many characters at once, as a driver of a PoseBatch.

Every per-character value is a row of an array: parameters ``(M,)``, clip times ``(M, C)``,
sync phases, state machine states. Each node evaluates for all ``M`` characters in one numpy
call over ``(M, N, .)`` poses (a Python loop over the graph's nodes, never over characters or
joints), and the result is written into the characters' rows of the batch after its sampling
and before its local and world matrices (and the GPU passes, which read them).

Each frame (``step``): state machine transitions (on parameters and the end flags of the last
step), each clip's effective weight in the output, clocks (a sync group's phase moves at the
weighted mean of its clips' rates), events crossed and root motion (``root_delta``, blended by
weight). Then ``write`` poses.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from sinewy.core.assets import Clip
from sinewy.core.tracks import DecodedClip

from .blend import (
    Poses,
    add,
    blend_into,
    crossfade,
    finish,
    make_additive,
    normalised,
    subtree_mask,
)
from .clips import AnimError, decoded, find_clip
from .events import AnimEvent, crossings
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
    StateMachine,
    clip_nodes,
    parse_condition,
)
from .rootmotion import RootTable

if TYPE_CHECKING:
    from sinewy.core.app import App

    from .animator import Animator
    from .batch import PoseBatch


def sample_clip(clip: DecodedClip, rest: Poses, times: np.ndarray) -> Poses:
    """``clip`` at ``times`` ``(M,)`` s for ``M`` characters: ``rest`` ``(1, N, .)`` where it
    has no track."""
    out = Poses(*(np.repeat(a, len(times), axis=0) for a in rest.arrays))
    frames = (np.asarray(times, np.float64) * clip.sample_rate)[:, None]
    for keys, target in zip(clip.channels, out.arrays, strict=True):
        if len(keys):
            target[:, keys.nodes] = keys.sample(keys.seek(frames), frames)
    return out


def mix(inputs: Sequence, weights: np.ndarray, player: GraphPlayer, who: np.ndarray) -> Poses:
    """The blend of ``inputs`` by ``weights`` ``(len(who), k)`` (normalised), each input
    evaluated only for the characters it weighs in for."""
    if len(who) == 0 or len(inputs) == 1:
        return inputs[0].evaluate(player, who)
    out = None
    for i, node in enumerate(inputs):
        rows = np.flatnonzero(weights[:, i] > 0)
        if len(rows) == len(who) and weights[:, i].min() >= 1:
            return node.evaluate(player, who)
        if not len(rows):
            continue
        pose = node.evaluate(player, who[rows])
        if out is None:
            out = Poses(*(np.zeros((len(who), *a.shape[1:]), a.dtype) for a in pose.arrays))
        blend_into(out, rows, pose, weights[rows, i])
    return finish(out)


class _Clip:
    def __init__(self, player: GraphPlayer, node: ClipNode, index: int) -> None:
        self.index = index
        self.clip = player._decoded(node.clip)
        self.duration = max(self.clip.duration, 0.0)
        self.speed, self.loop, self.additive = float(node.speed), node.loop, node.additive
        self.group = -1  # its sync group's index (their times stay at one phase)
        self.reference = None
        if node.additive:
            source = self.clip if node.reference is None else player._decoded(node.reference)
            self.reference = sample_clip(source, player.rest, np.array([node.reference_time]))
        self.events = sorted(player.graph.events.get(self.clip.name, {}).items(),
                             key=lambda item: item[1])
        motion = player.graph.root_motion
        self.root = None if motion is None or node.additive else RootTable(
            self.clip, player.root_node, player.rest, player.parents, player.levels,
            motion.axes, motion.yaw)

    def weigh(self, player: GraphPlayer, w: np.ndarray, wr: np.ndarray) -> None:
        player._weight[:, self.index] += w
        player._root_weight[:, self.index] += wr

    def evaluate(self, player: GraphPlayer, who: np.ndarray) -> Poses:
        times = player.times[who, self.index]
        poses = sample_clip(self.clip, player.rest, times)
        if self.root is not None:
            self.root.extract(poses, times)
        return poses if self.reference is None else make_additive(poses, self.reference)

    def reset(self, player: GraphPlayer, who: np.ndarray) -> None:
        player.times[who, self.index] = 0.0
        if self.group >= 0:  # the whole group restarts: its phases stay equal
            for clip in player._groups[self.group]:
                player.times[who, clip.index] = 0.0

    def clips(self) -> list[_Clip]:
        return [self]


class _Mixer:
    """Blend, blend spaces: inputs blended by per-character weights."""

    def __init__(self, player: GraphPlayer, node: Blend | BlendSpace1D | BlendSpace2D) -> None:
        self.node = node
        inputs = node.inputs if isinstance(node, Blend) else [n for _, n in node.points]
        self.inputs = [player._compile(n) for n in inputs]
        if isinstance(node, BlendSpace1D):
            self.at = np.array([x for x, _ in node.points])
        elif isinstance(node, BlendSpace2D):
            self.at = np.array([p for p, _ in node.points])
        if not isinstance(node, Blend) and node.sync:
            player._sync([n for n in self.inputs if isinstance(n, _Clip)])

    def weights(self, player: GraphPlayer) -> np.ndarray:
        node, m = self.node, player.count
        if isinstance(node, Blend):
            return np.stack([player._value(w) for w in node.weights], axis=1)
        k = len(self.inputs)
        w = np.zeros((m, k))
        if isinstance(node, BlendSpace1D):
            if k == 1:
                return np.ones((m, 1))
            x = player.parameters[node.parameter]
            i = np.clip(np.searchsorted(self.at, x) - 1, 0, k - 2)
            f = np.clip((x - self.at[i]) / (self.at[i + 1] - self.at[i]), 0.0, 1.0)
            rows = np.arange(m)
            w[rows, i], w[rows, i + 1] = 1 - f, f
            return w
        x = np.stack([player.parameters[p] for p in node.parameters], axis=1)
        if k == 1:
            return np.ones((m, 1))
        edge = self.at[None, :, :] - self.at[:, None, :]  # (k, k, 2): from i to j
        length2 = np.einsum("ijc,ijc->ij", edge, edge)
        np.fill_diagonal(length2, 1.0)
        along = np.einsum("mic,ijc->mij", x[:, None, :] - self.at[None], edge) / length2
        band = np.clip(1 - along, 0.0, 1.0)
        band[:, np.arange(k), np.arange(k)] = 1.0
        w = band.min(axis=2)
        nearest = np.argmin(((x[:, None, :] - self.at[None]) ** 2).sum(-1), axis=1)
        empty = w.sum(axis=1) <= 0
        w[empty, nearest[empty]] = 1.0
        return w / w.sum(axis=1, keepdims=True)

    def weigh(self, player: GraphPlayer, w: np.ndarray, wr: np.ndarray) -> None:
        weights = self.weights(player)
        total = weights.sum(axis=1, keepdims=True)
        weights = np.where(total > 0, weights / np.where(total > 0, total, 1), 0.0)
        for i, child in enumerate(self.inputs):
            child.weigh(player, w * weights[:, i], wr * weights[:, i])

    def evaluate(self, player: GraphPlayer, who: np.ndarray) -> Poses:
        return mix(self.inputs, normalised(self.weights(player)[who]), player, who)

    def reset(self, player: GraphPlayer, who: np.ndarray) -> None:
        for child in self.inputs:
            child.reset(player, who)

    def clips(self) -> list[_Clip]:
        return [c for child in self.inputs for c in child.clips()]


class _Over:
    """Add and Layer: a second input on a base, by a weight on the nodes of a mask."""

    def __init__(self, player: GraphPlayer, node: Add | Layer) -> None:
        self.node = node
        self.base = player._compile(node.base)
        self.top = player._compile(node.delta if isinstance(node, Add) else node.over)
        self.mask = np.ones(len(player.parents), np.float32) if node.mask is None else \
            player.mask(node.mask)
        self.root_share = float(self.mask[player.root_node]) if player.root_node >= 0 else 0.0

    def weigh(self, player: GraphPlayer, w: np.ndarray, wr: np.ndarray) -> None:
        amount = np.clip(player._value(self.node.weight), 0.0, 1.0)
        if isinstance(self.node, Add):
            self.base.weigh(player, w, wr)
            self.top.weigh(player, w * amount, np.zeros_like(wr))
            return
        share = amount * self.root_share
        self.base.weigh(player, w, wr * (1 - share))
        self.top.weigh(player, w * amount, wr * share)

    def evaluate(self, player: GraphPlayer, who: np.ndarray) -> Poses:
        base = self.base.evaluate(player, who)
        amount = player._value(self.node.weight)[who].astype(np.float32)
        on = np.flatnonzero(amount)
        if not len(on):
            return base
        weights = amount[on, None] * self.mask[None, :]
        top = self.top.evaluate(player, who[on])
        under = Poses(*(a[on] for a in base.arrays))
        done = add(under, top, weights) if isinstance(self.node, Add) else \
            crossfade(under, top, np.clip(weights, 0.0, 1.0))
        for target, values in zip(base.arrays, done.arrays, strict=True):
            target[on] = values
        return base

    def reset(self, player: GraphPlayer, who: np.ndarray) -> None:
        self.base.reset(player, who)
        self.top.reset(player, who)

    def clips(self) -> list[_Clip]:
        return self.base.clips() + self.top.clips()


class _States:
    """A state machine: current and previous state, crossfade progress, per character."""

    def __init__(self, player: GraphPlayer, node: StateMachine) -> None:
        self.names = [name for name, _ in node.states]
        self.states = [player._compile(n) for _, n in node.states]
        self.transitions = [
            (-1 if t.source == "*" else self.names.index(t.source), self.names.index(t.target),
             float(t.duration), [parse_condition(c) for c in t.when], t.at_end)
            for t in node.transitions]
        self.longest = [max(s.clips(), key=lambda c: c.duration).index if s.clips() else -1
                        for s in self.states]
        start = self.names.index(node.start) if node.start else 0
        m = player.count
        self.current = np.full(m, start, np.intp)
        self.previous = self.current.copy()
        self.elapsed = np.zeros(m)
        self.length = np.zeros(m)
        player._machines.append(self)

    def fade(self) -> np.ndarray:
        return np.where(self.length > 0, np.minimum(self.elapsed / np.maximum(self.length,
                                                                              1e-12), 1.0), 1.0)

    def transition(self, player: GraphPlayer, dt: float) -> None:
        self.elapsed += dt
        free = self.elapsed >= self.length
        ended = np.stack([player._ended[:, i] if i >= 0 else np.zeros(player.count, bool)
                          for i in self.longest], axis=1)
        ended = ended[np.arange(player.count), self.current]
        for source, target, duration, conditions, at_end in self.transitions:
            go = free & (self.current != target)
            if source >= 0:
                go &= self.current == source
            for name, compare, value in conditions:
                go &= compare(player.parameters[name], value)
            if at_end:
                go &= ended
            if not go.any():
                continue
            self.previous[go], self.current[go] = self.current[go], target
            self.elapsed[go], self.length[go] = 0.0, duration
            self.states[target].reset(player, go)
            free &= ~go

    def weights(self) -> np.ndarray:
        f = self.fade()
        s = np.arange(len(self.states))[None, :]
        return ((self.current[:, None] == s) * f[:, None]
                + (self.previous[:, None] == s) * (1 - f)[:, None])

    def weigh(self, player: GraphPlayer, w: np.ndarray, wr: np.ndarray) -> None:
        weights = self.weights()
        for i, state in enumerate(self.states):
            state.weigh(player, w * weights[:, i], wr * weights[:, i])

    def evaluate(self, player: GraphPlayer, who: np.ndarray) -> Poses:
        return mix(self.states, self.weights()[who], player, who)

    def reset(self, player: GraphPlayer, who: np.ndarray) -> None:
        for state in self.states:
            state.reset(player, who)

    def clips(self) -> list[_Clip]:
        return [c for state in self.states for c in state.clips()]


class GraphPlayer:
    """``graph`` played on ``animators`` (instances of one hierarchy), resolving clip names in
    ``clips`` (default: the first animator's). It puts them in one batch (``batch``, default
    the first animator's; give an App's ``PoseBatch`` resource in an App) and drives it.

    ``parameters[name]`` is a writable ``(M,)`` array (``set`` writes one or all), ``speed`` the
    per-character time scale, ``root_delta`` ``(M, 4)`` the last step's root motion (model
    space dx, dy, dz and yaw), ``events`` the last step's ``AnimEvent`` list."""

    def __init__(self, graph: Graph, animators: Sequence[Animator], *,
                 clips: Sequence[Clip] | None = None, batch: PoseBatch | None = None) -> None:
        if not animators:
            raise ValueError("GraphPlayer: expected at least one animator")
        self.graph = graph
        self.animators = list(animators)
        first = self.animators[0].skeleton
        for animator in self.animators[1:]:
            if list(animator.skeleton.nodes.names) != list(first.nodes.names):
                raise AnimError("GraphPlayer: the animators' node hierarchies differ: a graph "
                                "plays on instances of one skeleton")
        self.names = list(first.nodes.names)
        self.parents, self.levels = first.parents, first.levels
        self.clip_list = list(self.animators[0].clips if clips is None else clips)
        self.count = m = len(self.animators)
        self.rest = Poses(*(np.asarray(a, np.float32)[None] for a in (
            first.nodes.translation, first.nodes.rotation, first.nodes.scale)))
        self.parameters = {name: np.full(m, float(v)) for name, v in graph.parameters.items()}
        self.speed = np.ones(m)
        self._everyone = np.arange(m)
        motion = graph.root_motion
        self.root_node = -1 if motion is None else self._node_index(motion.node, "root_motion")
        self._groups: list[list[_Clip]] = []
        self._machines: list[_States] = []
        self._masks: dict[Mask, np.ndarray] = {}
        self._clips = [_Clip(self, node, i) for i, node in enumerate(clip_nodes(graph.root))]
        self._next_clip = 0
        self._root = self._compile(graph.root)
        named: dict[str, list[_Clip]] = {}
        for node, runtime in zip(clip_nodes(graph.root), self._clips, strict=True):
            if node.sync is not None:
                named.setdefault(node.sync, []).append(runtime)
        for group in named.values():
            self._sync(group)
        self.times = np.zeros((m, len(self._clips)))
        self._ended = np.zeros((m, len(self._clips)), bool)
        self._weight = np.zeros((m, len(self._clips)))
        self._root_weight = np.zeros_like(self._weight)
        self.root_delta = np.zeros((m, 4))
        self.events: list[AnimEvent] = []
        self.batch = batch if batch is not None else self.animators[0].batch
        for animator in self.animators:
            self.batch.add(animator)
        self._rows: np.ndarray | None = None
        self._layout = -1
        self.batch.drivers.append(self)
        self.batch.pose()

    @classmethod
    def in_app(cls, app: App, graph: Graph, characters: Sequence) -> GraphPlayer:
        """``graph`` on ``characters`` (``spawn_asset`` instances or Animators) in ``app``'s
        batch (the App is built first if it was not): events are sent as App events, root
        motion moves the characters' transforms."""
        from .batch import PoseBatch

        app.build()
        animators = [getattr(c, "animator", c) for c in characters]
        return cls(graph, animators, batch=app.resource(PoseBatch))

    # the user's side ----------------------------------------------------------------------

    def set(self, name: str, value: float | np.ndarray, index: int | None = None) -> None:
        """Set parameter ``name`` for every character (or character ``index``)."""
        if name not in self.parameters:
            raise KeyError(f"GraphPlayer.set: no parameter {name!r} (parameters: "
                           f"{', '.join(self.parameters) or 'none'})")
        target = self.parameters[name]
        target[slice(None) if index is None else index] = value

    def state(self, index: int, machine: int = 0) -> str:
        """The current state of character ``index`` in the graph's ``machine``-th machine."""
        states = self._machines[machine]
        return states.names[int(states.current[index])]

    def mask(self, mask: Mask) -> np.ndarray:
        """Per-node weights of ``mask`` on this skeleton."""
        if mask not in self._masks:
            self._masks[mask] = subtree_mask(self.parents, self.names, mask.include,
                                             mask.exclude, where="Mask")
        return self._masks[mask]

    def advance(self, dt: float) -> None:
        """Step the batch's clocks (this player's included) by ``dt`` and pose it."""
        self.batch.advance(dt)

    # the batch's side ---------------------------------------------------------------------

    def step(self, dt: float) -> None:
        """Transitions, weights, clocks, events and root motion of one frame of ``dt`` s."""
        for machine in self._machines:
            machine.transition(self, dt)
        self._weight[:] = 0.0
        self._root_weight[:] = 0.0
        ones = np.ones(self.count)
        self._root.weigh(self, ones, ones)
        steps = self._steps(dt)
        self.events = []
        self.root_delta[:] = 0.0
        total = np.zeros(self.count)
        for clip in self._clips:
            t0, step = self.times[:, clip.index], steps[:, clip.index]
            if clip.events:
                self._send(clip, t0, step)
            if clip.root is not None:
                wr = self._root_weight[:, clip.index]
                if wr.any():
                    self.root_delta += wr[:, None] * clip.root.motion(t0, step, clip.loop)
                    total += wr
            d = clip.duration
            if d <= 0:
                continue
            if clip.loop:
                passed = t0 + step
                self._ended[:, clip.index] = np.floor(passed / d) != 0
                self.times[:, clip.index] = np.mod(passed, d)
            else:
                self.times[:, clip.index] = np.clip(t0 + step, 0.0, d)
                self._ended[:, clip.index] = (self.times[:, clip.index] >= d) & (step > 0) | \
                    (self.times[:, clip.index] <= 0) & (step < 0)
        used = total > 0
        self.root_delta[used] /= total[used, None]

    def write(self, batch: PoseBatch) -> None:
        """Pose every character into its rows of ``batch`` (after sampling, before matrices)."""
        if self._layout != batch.layout_version:
            size = len(self.names)
            offsets = np.array([batch.offset_of(a) for a in self.animators], np.intp)
            self._rows = offsets[:, None] + np.arange(size)[None, :]
            self._layout = batch.layout_version
        poses = self._root.evaluate(self, self._everyone)
        rows = self._rows
        batch.translation[rows] = poses.translation
        batch.rotation[rows] = poses.rotation
        batch.scale[rows] = poses.scale

    # building -----------------------------------------------------------------------------

    def _compile(self, node: Node):
        if isinstance(node, ClipNode):
            runtime = self._clips[self._next_clip]
            self._next_clip += 1
            return runtime
        if isinstance(node, Blend | BlendSpace1D | BlendSpace2D):
            return _Mixer(self, node)
        if isinstance(node, Add | Layer):
            return _Over(self, node)
        if isinstance(node, StateMachine):
            return _States(self, node)
        raise TypeError(f"GraphPlayer: {node!r} is not a graph node")

    def _sync(self, group: list[_Clip]) -> None:
        taken = {id(c) for g in self._groups for c in g}
        group = [c for c in group if id(c) not in taken]
        if len(group) > 1:
            for clip in group:
                clip.group = len(self._groups)
            self._groups.append(group)

    def _decoded(self, clip: str | Clip | DecodedClip) -> DecodedClip:
        if isinstance(clip, DecodedClip):
            found = clip
        else:
            found = decoded(clip if isinstance(clip, Clip) else
                            find_clip(self.clip_list, clip, source="graph"))
        if found.max_node >= len(self.names):
            raise AnimError(f"graph: clip {found.name!r} animates node {found.max_node}, but "
                            f"the skeleton has {len(self.names)} nodes: retarget it "
                            "(sinewy.anim.retarget)")
        return found

    def _node_index(self, name: str, where: str) -> int:
        if name not in self.names:
            raise AnimError(f"graph: {where}: no node {name!r} in the skeleton")
        return self.names.index(name)

    def _value(self, weight: float | str) -> np.ndarray:
        if isinstance(weight, str):
            return self.parameters[weight]
        return np.full(self.count, float(weight))

    def _steps(self, dt: float) -> np.ndarray:
        """Each clip's step this frame (s, unwrapped); the clips of a sync group start together
        and move by one phase step (a fraction of each one's duration), at the weighted mean
        rate of the group's clips."""
        speeds = np.array([c.speed for c in self._clips])
        steps = dt * self.speed[:, None] * speeds[None, :]
        for group in self._groups:
            cols = [c.index for c in group]
            durations = np.array([max(c.duration, 1e-9) for c in group])
            rates = speeds[cols] / durations
            w = self._weight[:, cols]
            total = w.sum(axis=1)
            rate = np.where(total > 0, (w * rates).sum(axis=1) / np.where(total > 0, total, 1),
                            rates.mean())
            steps[:, cols] = (dt * self.speed * rate)[:, None] * durations[None, :]
        return steps

    def _send(self, clip: _Clip, t0: np.ndarray, step: np.ndarray) -> None:
        heavy = self._weight[:, clip.index] >= self.graph.event_weight
        for name, at in clip.events:
            counts = np.where(heavy, crossings(t0, step, float(at), clip.duration,
                                               loop=clip.loop), 0)
            for index in np.flatnonzero(counts):
                self.events.append(AnimEvent(name, clip.clip.name, float(at), int(counts[index]),
                                             int(index), self.animators[index], self))
