"""The runtime nodes of a ``GraphPlayer``: each evaluates a graph node for a set of characters
(``who``, rows of the player's arrays) in one numpy pass over their ``(len(who), N, .)`` poses,
and spreads the weights it gives its inputs (``weigh``: for sync groups, events and root
motion).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from sinewy.core.tracks import DecodedClip

from .blend import Poses, add, blend_into, crossfade, finish, make_additive, normalised
from .graph import (
    Add,
    Blend,
    BlendSpace1D,
    BlendSpace2D,
    ClipNode,
    Layer,
    StateMachine,
    parse_condition,
)
from .rootmotion import RootTable

if TYPE_CHECKING:
    from .player import GraphPlayer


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


class PlayedClip:
    def __init__(self, player: GraphPlayer, node: ClipNode, index: int) -> None:
        self.index = index
        self.clip = player._decoded(node.clip)
        self.source = player._source(node.clip)  # the Clip (blend channel weight tracks)
        self.duration = max(self.clip.duration, 0.0)
        self.speed, self.loop, self.additive = float(node.speed), node.loop, node.additive
        self.group = -1  # its sync group's index (their times stay at one phase)
        self.reference = None
        if node.additive:
            source = self.clip if node.reference is None else player._decoded(node.reference)
            self.reference = sample_clip(source, player.rest, np.array([node.reference_time]))
        named = {**player._stored_events(node.clip), **player.graph.events.get(self.clip.name, {})}
        self.events = sorted(named.items(), key=lambda item: item[1])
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

    def clips(self) -> list[PlayedClip]:
        return [self]


class PlayedMix:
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
            player._sync([n for n in self.inputs if isinstance(n, PlayedClip)])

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

    def clips(self) -> list[PlayedClip]:
        return [c for child in self.inputs for c in child.clips()]


class PlayedOver:
    """Add and Layer: a second input on a base, by a weight on the nodes of a mask."""

    def __init__(self, player: GraphPlayer, node: Add | Layer) -> None:
        self.node = node
        self.base = player._compile(node.base)
        self.top = player._compile(node.delta if isinstance(node, Add) else node.over)
        self.mask = np.ones(len(player.parents), np.float32) if node.mask is None else \
            player.mask(node.mask)
        self.root_share = float(self.mask[player.root_node]) if player.root_node >= 0 else 0.0
        self.columns = np.flatnonzero(self.mask > 0)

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
        cols = self.columns  # only the mask's nodes change
        weights = amount[on, None] * self.mask[None, cols]
        top = self.top.evaluate(player, who[on])
        at = np.ix_(on, cols)
        under = Poses(*(a[at] for a in base.arrays))
        over = Poses(*(a[:, cols] for a in top.arrays))
        done = add(under, over, weights) if isinstance(self.node, Add) else \
            crossfade(under, over, np.clip(weights, 0.0, 1.0))
        for target, values in zip(base.arrays, done.arrays, strict=True):
            target[at] = values
        return base

    def reset(self, player: GraphPlayer, who: np.ndarray) -> None:
        self.base.reset(player, who)
        self.top.reset(player, who)

    def clips(self) -> list[PlayedClip]:
        return self.base.clips() + self.top.clips()


class PlayedStates:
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

    def clips(self) -> list[PlayedClip]:
        return [c for state in self.states for c in state.clips()]
