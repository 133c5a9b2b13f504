"""``GraphPlayer``: one graph played on many characters at once, as a driver of a PoseBatch.

Every per-character value is a row of an array: parameters ``(M,)``, clip times ``(M, C)``,
state machine states. Each node evaluates for all ``M`` characters in one numpy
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

from .blend import Poses, subtree_mask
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
)
from .nodes import PlayedClip, PlayedMix, PlayedOver, PlayedStates

if TYPE_CHECKING:
    from sinewy.core.app import App

    from .animator import Animator
    from .batch import PoseBatch
    from .pose import Skeleton


def member_rows(batch: PoseBatch, animators: Sequence[Animator],
                size: int) -> tuple[np.ndarray, np.ndarray]:
    """Which of ``animators`` are members of ``batch`` (indices) and their rows: ``(K, size)``
    indices, or one slice when they lie in one block (``read_rows``, ``write_rows``)."""
    members = {id(m) for m in batch.members}
    present = np.array([i for i, a in enumerate(animators) if id(a) in members], np.intp)
    offsets = np.array([batch.offset_of(animators[i]) for i in present], np.intp)
    rows = offsets.reshape(-1, 1) + np.arange(size)[None, :]
    if len(rows) and np.array_equal(rows.ravel(), np.arange(rows[0, 0], rows[0, 0] + rows.size)):
        return present, slice(int(rows[0, 0]), int(rows[0, 0]) + rows.size)  # one block
    return present, rows


def read_rows(array: np.ndarray, rows: np.ndarray | slice, count: int) -> np.ndarray:
    """``array``'s rows ``rows`` (from ``member_rows``) as ``(K, size, .)``."""
    if isinstance(rows, slice):
        return array[rows].reshape(count, -1, *array.shape[1:])
    return array[rows]


def write_rows(array: np.ndarray, rows: np.ndarray | slice, values: np.ndarray) -> None:
    """Write ``(K, size, .)`` ``values`` into ``array``'s rows ``rows``."""
    array[rows] = values.reshape(-1, *array.shape[1:]) if isinstance(rows, slice) else values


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
        self._own_clips = clips is None  # the first animator's: a reload of it brings new ones
        self.count = m = len(self.animators)
        self.parameters = {name: np.full(m, float(v)) for name, v in graph.parameters.items()}
        self.speed = np.ones(m)
        self._everyone = np.arange(m)
        self._build(first, list(self.animators[0].clips if clips is None else clips))
        self.times = np.zeros((m, len(self._clips)))
        self._ended = np.zeros((m, len(self._clips)), bool)
        self._weight = np.zeros((m, len(self._clips)))
        self._root_weight = np.zeros_like(self._weight)
        self.root_delta = np.zeros((m, 4))
        self.events: list[AnimEvent] = []
        self.batch = batch if batch is not None else self.animators[0].batch
        for animator in self.animators:
            self.batch.add(animator)
        self._present = self._everyone
        self._alive = np.ones(m, bool)  # characters in the batch: the others send no events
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

    def _build(self, skeleton: Skeleton, clips: list[Clip]) -> None:
        """Compile the graph on ``skeleton`` with the clips named from ``clips``."""
        graph = self.graph
        self.parents, self.levels = skeleton.parents, skeleton.levels
        self.clip_list = clips
        self.rest = Poses(*(np.asarray(a, np.float32)[None] for a in (
            skeleton.nodes.translation, skeleton.nodes.rotation, skeleton.nodes.scale)))
        motion = graph.root_motion
        self.root_node = -1 if motion is None else self._node_index(motion.node, "root_motion")
        self._groups: list[list[PlayedClip]] = []
        self._machines: list[PlayedStates] = []
        self._masks: dict[Mask, np.ndarray] = {}
        self._clips = [PlayedClip(self, node, i) for i, node in enumerate(clip_nodes(graph.root))]
        self._next_clip = 0
        self._root = self._compile(graph.root)
        named: dict[str, list[PlayedClip]] = {}
        for node, runtime in zip(clip_nodes(graph.root), self._clips, strict=True):
            if node.sync is not None:
                named.setdefault(node.sync, []).append(runtime)
        for group in named.values():
            self._sync(group)

    def replace(self, old: Animator, new: Animator) -> bool:
        """Drive ``new`` in place of ``old`` (its character reloaded from its file), keeping
        the clocks, parameters and states; the graph is compiled again on the new file's
        skeleton and clips (when they are this player's). False, the player letting go of the
        character, when its node names differ or a clip the graph names is gone."""
        index = next((i for i, animator in enumerate(self.animators) if animator is old), None)
        if index is None or list(new.skeleton.nodes.names) != self.names:
            return False
        if self._own_clips and index == 0:
            kept = (self.parents, self.levels, self.clip_list, self.rest, self.root_node,
                    self._groups, self._machines, self._masks, self._clips, self._next_clip,
                    self._root)
            states = [(m.current, m.previous, m.elapsed, m.length) for m in self._machines]
            try:
                self._build(new.skeleton, list(new.clips))
            except AnimError:
                (self.parents, self.levels, self.clip_list, self.rest, self.root_node,
                 self._groups, self._machines, self._masks, self._clips, self._next_clip,
                 self._root) = kept
                return False
            for machine, (current, previous, elapsed, length) in zip(
                    self._machines, states, strict=True):
                machine.current, machine.previous = current, previous
                machine.elapsed, machine.length = elapsed, length
        self.animators[index] = new
        self.batch.add(new)
        self._layout = -1
        return True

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

    def clip_weights(self) -> np.ndarray:
        """Each clip node's weight in the output at the last step, ``(M, clip nodes)`` in the
        graph's order (``graph.clip_nodes(graph.root)``); a copy."""
        return self._weight.copy()

    def mask(self, mask: Mask) -> np.ndarray:
        """Per-node weights of ``mask`` on this skeleton."""
        if mask not in self._masks:
            self._masks[mask] = subtree_mask(self.parents, self.names, mask.include,
                                             mask.exclude, mask.weights, where="graph: Mask")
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
        """Pose every character into its rows of ``batch`` (after sampling, before matrices);
        a character whose animator left the batch (despawned) is skipped."""
        if self._layout != batch.layout_version:
            self._present, self._rows = member_rows(batch, self.animators, len(self.names))
            self._alive[:] = False
            self._alive[self._present] = True
            self._layout = batch.layout_version
        poses = self._root.evaluate(self, self._present)
        if len(self.animators[0].weights):
            self._write_weights()
        for target, values in zip((batch.translation, batch.rotation, batch.scale),
                                  poses.arrays, strict=True):
            write_rows(target, self._rows, values)

    # building -----------------------------------------------------------------------------

    def _compile(self, node: Node):
        if isinstance(node, ClipNode):
            runtime = self._clips[self._next_clip]
            self._next_clip += 1
            return runtime
        if isinstance(node, Blend | BlendSpace1D | BlendSpace2D):
            return PlayedMix(self, node)
        if isinstance(node, Add | Layer):
            return PlayedOver(self, node)
        if isinstance(node, StateMachine):
            return PlayedStates(self, node)
        raise TypeError(f"GraphPlayer: {node!r} is not a graph node")

    def _sync(self, group: list[PlayedClip]) -> None:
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

    def _source(self, clip: str | Clip | DecodedClip) -> Clip | None:
        if isinstance(clip, DecodedClip):
            return None
        return clip if isinstance(clip, Clip) else find_clip(self.clip_list, clip)

    def _stored_events(self, clip: str | Clip | DecodedClip) -> dict[str, float]:
        """The events stored with a clip (``Clip.event_names``/``event_times``: a sidecar
        read by the converter); a graph's ``events`` for the clip take precedence."""
        found = self._source(clip)
        if found is None:
            return {}
        return dict(zip(found.event_names, map(float, found.event_times), strict=True))

    def _write_weights(self) -> None:
        """Blend channel weights (face morphs): the rest weights plus each clip's change from
        them by its weight in the output, one interpolation per weight track for every
        character at once."""
        rest = self.animators[0].rest_weights
        weights = np.repeat(rest[None].astype(np.float64), self.count, axis=0)
        for clip in self._clips:
            source, w = clip.source, self._weight[:, clip.index]
            if source is None or not len(source.weight_channel) or not w.any():
                continue
            frames = self.times[:, clip.index] * source.sample_rate
            offsets = source.weight_key_offset.tolist()
            for track, channel in enumerate(source.weight_channel.tolist()):
                keys = slice(offsets[track], offsets[track + 1])
                sampled = np.interp(frames, source.weight_key_frames[keys].astype(np.float64),
                                    source.weight_values[keys])
                weights[:, channel] += w * (sampled - rest[channel])
        for index in self._present:
            self.animators[index].weights[:] = weights[index]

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

    def _send(self, clip: PlayedClip, t0: np.ndarray, step: np.ndarray) -> None:
        heavy = (self._weight[:, clip.index] >= self.graph.event_weight) & self._alive
        for name, at in clip.events:
            counts = np.where(heavy, crossings(t0, step, float(at), clip.duration,
                                               loop=clip.loop), 0)
            for index in np.flatnonzero(counts):
                self.events.append(AnimEvent(name, clip.clip.name, float(at), int(counts[index]),
                                             int(index), self.animators[index], self))
