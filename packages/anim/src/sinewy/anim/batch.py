"""The batched pass: every member Animator's nodes stacked in one set of arrays, sampled,
composed and posed together.

Members sharing a node hierarchy (instances of one asset) lie next to each other, so that their
local matrices are one ``(M, N, 4, 4)`` block: world matrices are one batched product per depth
level per asset (a ``WorldPass`` made with the layout), not per character. Sampling is one call
per clip being played: every track of every channel of all members playing it at once
(``DecodedClip.tracks``: a frame per member, each track's segment found by one batched search),
not per character or channel.
Crossfading members also sample the clip they fade from, then blend towards the new one.
Members with blend channels sample their weights each (``Animator.weights``).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from sinewy.core.alloc import Arena
from sinewy.core.assets import ROTATION, SCALE, TRANSLATION
from sinewy.core.math import WorldPass, trs_compose
from sinewy.core.tracks import DecodedClip

from .pose import Skeleton
from .sampling import Pose, blend_poses

if TYPE_CHECKING:
    from .animator import Animator

_WIDTHS = (3, 4, 3)  # translation, rotation, scale


@dataclass(eq=False)
class _Kind:
    """The members sharing one hierarchy: rows ``start:start + count * size``."""

    skeleton: Skeleton
    start: int
    count: int

    @property
    def stop(self) -> int:
        return self.start + self.count * len(self.skeleton)


@dataclass(eq=False)
class _Playing:
    """The members that sample one clip, as their current clip or the one they fade from."""

    clip: DecodedClip
    fading: bool
    members: list[int]
    rows: list[np.ndarray] = field(default_factory=list)  # per channel (M, K_c): pose rows
    spans: list[slice] = field(default_factory=list)  # per channel, its tracks in clip.tracks


class PoseBatch:
    """Stacked poses of Animators. ``advance(dt)`` moves every member's clock and poses them;
    ``pose()`` samples and composes without moving. ``translation``/``rotation``/``scale``
    ``(B, .)``, ``local`` and ``world`` ``(B, 4, 4)`` and ``local_rows`` ``(B, 3, 4)`` (the top
    rows of ``local``, as the GPU world pass reads them) hold every member's rows; arrays come
    from ``arena`` when given. ``world`` is computed on demand (``world_of``) unless
    ``compute_world`` is set, when each ``pose()`` computes it for everyone."""

    def __init__(self, arena: Arena | None = None, *, compute_world: bool = True) -> None:
        self.arena = arena
        self.compute_world = compute_world
        self.members: list[Animator] = []
        self.offsets = np.zeros(0, np.intp)
        self._index: dict[int, int] = {}
        self.kinds: list[_Kind] = []
        self.layout_version = 0
        self._playing: list[_Playing] = []
        self._fading: list[int] = []  # members crossfading
        self._weighted: list[Animator] = []  # members with blend channels
        self._moved: dict[int, list[np.ndarray]] = {}  # poses of members from other batches
        # graph players, IK passes: ``step(dt)`` after the clocks, ``write(batch)`` over the
        # sampled pose before the matrices, in this order; ``replace(old, new)`` drives the
        # animator of a reloaded character in place of its old one (sinewy.anim.spawn)
        self.drivers: list = []
        self._arrays: list[np.ndarray] = []
        self._world_passes: list[WorldPass] = []
        self._layout_dirty = True
        self._sampling_dirty = True
        self._world_valid = False
        self._allocate(0)

    # membership ------------------------------------------------------------------------

    def __len__(self) -> int:
        return len(self.members)

    def add(self, animator: Animator) -> None:
        """Make ``animator`` a member (leaving the batch it was in), keeping its pose (a new
        animator is posed now). Adding many costs one new layout, at the next use."""
        previous = animator._batch
        if previous is self:
            return
        if previous is not None:
            self._moved[id(animator)] = [a.copy() for a in previous.pose_of(animator)]
            previous.remove(animator)
        self.members.append(animator)
        animator._batch = self
        self._layout_dirty = True
        if previous is None:
            self.pose()

    def remove(self, animator: Animator) -> None:
        """Drop ``animator`` (it keeps nothing of the batch's arrays)."""
        self.members.remove(animator)
        self._moved.pop(id(animator), None)
        animator._batch = None
        self._layout_dirty = True

    def sync(self, animators: Iterable[Animator]) -> None:
        """Make the members exactly ``animators`` (those of an App's world), in that order of
        arrival."""
        wanted = {id(a): a for a in animators}
        for gone in [a for a in self.members if id(a) not in wanted]:
            self.remove(gone)
        for animator in wanted.values():
            if animator._batch is not self:
                self.add(animator)

    def changed(self) -> None:
        """A member started another clip or a fade ended: regroup before the next sample."""
        self._sampling_dirty = True

    # the pass --------------------------------------------------------------------------

    def advance(self, dt: float, members: Iterable[Animator] | None = None) -> None:
        """Move the clocks of ``members`` (default: all, and the drivers) by ``dt`` seconds,
        then ``pose()``."""
        for animator in self.members if members is None else members:
            animator._step(dt)
        if members is None:
            for driver in self.drivers:
                driver.step(dt)
        self.pose()

    def pose(self) -> None:
        """Sample every member's clip (and the one it fades from) at its time, blend the fades,
        compose the local matrices (and the world matrices with ``compute_world``)."""
        self._relayout()
        if self._sampling_dirty:
            self._regroup()
        self.translation[:] = self.rest_translation
        self.rotation[:] = self.rest_rotation
        self.scale[:] = self.rest_scale
        if self._fading:
            self.fade_translation[:] = self.rest_translation
            self.fade_rotation[:] = self.rest_rotation
            self.fade_scale[:] = self.rest_scale
        for playing in self._playing:
            self._sample(playing)
        if self._fading:
            self._blend()
        for animator in self._weighted:
            animator._pose_weights()
        for driver in self.drivers:
            driver.write(self)
        trs_compose(self.translation, self.rotation, self.scale, out=self.local)
        np.copyto(self.local_rows, self.local[:, :3, :])
        self._world_valid = False
        if self.compute_world:
            self._world()

    def pose_of(self, animator: Animator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Views of ``animator``'s translation, rotation and scale rows."""
        rows = self._rows(animator)
        return self.translation[rows], self.rotation[rows], self.scale[rows]

    def world_of(self, animator: Animator) -> np.ndarray:
        """A view of ``animator``'s world matrices ``(N, 4, 4)`` of the last ``pose()``."""
        return self.world_matrices()[self._rows(animator)]

    def world_matrices(self) -> np.ndarray:
        """Every row's world matrix ``(B, 4, 4)`` of the last ``pose()`` (computed if stale)."""
        if not self._world_valid:
            self._world()
        return self.world

    def offset_of(self, animator: Animator) -> int:
        """The first row of ``animator``'s nodes."""
        self._relayout()
        return int(self.offsets[self._index[id(animator)]])

    def _rows(self, animator: Animator) -> slice:
        start = self.offset_of(animator)
        return slice(start, start + len(animator.skeleton))

    def _world(self) -> None:
        for world_pass in self._world_passes:
            world_pass.run()
        self._world_valid = True

    # sampling ----------------------------------------------------------------------------

    def _sample(self, playing: _Playing) -> None:
        tracks = playing.clip.tracks
        if not len(tracks):
            return
        members = self.members
        times = [members[m]._fade.time if playing.fading else members[m].time
                 for m in playing.members]
        column = np.array(times, dtype=np.float64)[:, None]
        column *= playing.clip.sample_rate
        values = tracks.sample(tracks.seek(column), column)
        targets = (self.fade_translation, self.fade_rotation, self.fade_scale) if \
            playing.fading else (self.translation, self.rotation, self.scale)
        for target, rows, span, width in zip(targets, playing.rows, playing.spans, _WIDTHS,
                                             strict=True):
            if rows.shape[1]:
                target[rows] = values[:, span, :width]

    def _blend(self) -> None:
        rows, weights = [], []
        for index in self._fading:
            animator, start = self.members[index], int(self.offsets[index])
            rows.append(np.arange(start, start + len(animator.skeleton)))
            weights.append(np.full(len(animator.skeleton), animator._fade.weight, np.float32))
        at = np.concatenate(rows)
        old = Pose(self.fade_translation[at], self.fade_rotation[at], self.fade_scale[at])
        new = Pose(self.translation[at], self.rotation[at], self.scale[at])
        blend_poses(old, new, np.concatenate(weights), out=new)
        self.translation[at], self.rotation[at], self.scale[at] = (
            new.translation, new.rotation, new.scale)

    def _regroup(self) -> None:
        groups: dict[tuple[int, bool], _Playing] = {}
        for index, animator in enumerate(self.members):
            roles = [(animator._clip, False)]
            if animator._fade is not None:
                roles.append((animator._fade.clip, True))
            for clip, fading in roles:
                if clip is None:
                    continue
                key = (id(clip), fading)
                if key not in groups:
                    groups[key] = _Playing(clip, fading, [])
                groups[key].members.append(index)
        for playing in groups.values():
            offsets = self.offsets[playing.members][:, None]
            tracks = playing.clip.tracks
            playing.spans = [tracks.channel_span(c) for c in (TRANSLATION, ROTATION, SCALE)]
            playing.rows = [offsets + tracks.nodes[None, span] for span in playing.spans]
        self._playing = list(groups.values())
        self._fading = [i for i, a in enumerate(self.members) if a._fade is not None]
        self._weighted = [a for a in self.members if len(a.weights)]
        self._sampling_dirty = False

    # layout ------------------------------------------------------------------------------

    def _relayout(self) -> None:
        if not self._layout_dirty:
            return
        by_kind: dict[int, list[Animator]] = {}
        for animator in self.members:
            by_kind.setdefault(id(animator.skeleton.nodes), []).append(animator)
        ordered = [a for group in by_kind.values() for a in group]
        sizes = np.array([len(a.skeleton) for a in ordered], np.intp)
        offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.intp)
        self.members = ordered
        self.offsets = offsets[:-1]
        self._index = {id(a): i for i, a in enumerate(ordered)}
        self.kinds = []
        at = 0
        for group in by_kind.values():
            self.kinds.append(_Kind(group[0].skeleton, at, len(group)))
            at += len(group) * len(group[0].skeleton)
        self._allocate(int(offsets[-1]))
        self._world_passes = []
        for kind in self.kinds:
            block = (kind.count, len(kind.skeleton), 4, 4)
            self._world_passes.append(WorldPass(
                self.local[kind.start:kind.stop].reshape(block), kind.skeleton.parents,
                kind.skeleton.levels, self.world[kind.start:kind.stop].reshape(block)))
        for animator, start in zip(ordered, self.offsets, strict=True):
            nodes = animator.skeleton.nodes
            rows = slice(int(start), int(start) + len(nodes))
            self.rest_translation[rows] = nodes.translation
            self.rest_rotation[rows] = nodes.rotation
            self.rest_scale[rows] = nodes.scale
        self.translation[:] = self.rest_translation
        self.rotation[:] = self.rest_rotation
        self.scale[:] = self.rest_scale
        self._layout_dirty = False
        for animator in ordered:
            pose = self._moved.pop(id(animator), None)
            if pose is not None:
                for target, values in zip(self.pose_of(animator), pose, strict=True):
                    target[:] = values
        self._moved.clear()
        self._sampling_dirty = True
        self._world_valid = False
        self.layout_version += 1

    def _allocate(self, rows: int) -> None:
        for array in self._arrays:
            if self.arena is not None:
                self.arena.free_array(array)
        self._arrays = []

        def make(*shape: int) -> np.ndarray:
            array = (np.empty(shape, np.float32) if self.arena is None
                     else self.arena.alloc_array(shape, np.float32))
            self._arrays.append(array)
            return array

        for prefix in ("", "rest_", "fade_"):
            for name, width in zip(("translation", "rotation", "scale"), _WIDTHS, strict=True):
                setattr(self, prefix + name, make(rows, width))
        self.local = make(rows, 4, 4)
        self.world = make(rows, 4, 4)
        self.local_rows = make(rows, 3, 4)
