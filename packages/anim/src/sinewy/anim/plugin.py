"""The animation plugin: advances every ``Animator`` component in ``Stage.ANIMATION``.

Each frame an animator's clock moves by ``app.time.dt * speed`` (looping or holding at the end),
its clip is sampled into its pose (blended with the previous clip while a crossfade runs) and its
skeleton's world matrices are recomputed, ready for skinning or drawing.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field

import esper
import numpy as np
from sinewy.anim.pose import Skeleton
from sinewy.anim.sampling import ClipSampler, Pose, blend_poses
from sinewy.core.app import App, Stage
from sinewy.core.assets import Clip, Nodes
from sinewy.core.console import add_plugin_commands
from sinewy.core.plugin import Plugin, hookimpl


@dataclass
class _Fade:
    sampler: ClipSampler
    time: float
    duration: float
    elapsed: float = 0.0


@dataclass
class Animator:
    """Plays clips on one node hierarchy: ``world`` holds its model-space matrices after each
    ANIMATION stage. ``speed`` scales time; ``loop`` wraps at the clip's end (else it holds)."""

    skeleton: Skeleton
    sampler: ClipSampler | None = None
    time: float = 0.0
    speed: float = 1.0
    loop: bool = True
    pose: Pose = field(init=False)
    _fade: _Fade | None = field(default=None, init=False, repr=False)
    _fade_pose: Pose = field(init=False, repr=False)
    _rest: Pose = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._rest = self.skeleton.rest_pose()
        self.pose = self.skeleton.rest_pose()
        self._fade_pose = self.skeleton.rest_pose()

    @classmethod
    def for_nodes(cls, nodes: Nodes, clip: Clip | None = None, **options: float | bool
                  ) -> Animator:
        """An animator over ``nodes`` playing ``clip`` (rest pose when None)."""
        skeleton = Skeleton(nodes)
        sampler = None if clip is None else ClipSampler(clip, len(skeleton))
        return cls(skeleton, sampler, **options)

    @property
    def world(self) -> np.ndarray:
        """World matrices ``(N, 4, 4)`` of the last posed frame."""
        return self.skeleton.world

    def play(self, clip: Clip, *, crossfade: float = 0.0, time: float = 0.0) -> None:
        """Switch to ``clip`` at ``time``, blending from the current clip over ``crossfade`` s."""
        if crossfade > 0 and self.sampler is not None:
            self._fade = _Fade(self.sampler, self.time, crossfade)
        else:
            self._fade = None
        self.sampler = ClipSampler(clip, len(self.skeleton))
        self.time = time

    def advance(self, dt: float) -> None:
        """Move the clock by ``dt`` seconds, sample and pose the skeleton."""
        step = dt * self.speed
        self.time = self._wrap(self.time + step, self.sampler)
        # Each frame starts from rest: a clip has no tracks for the channels it keeps at rest,
        # so what an earlier clip (or fade) left there must not stay.
        self.pose.copy_from(self._rest)
        if self.sampler is not None:
            self.sampler.sample(self.time, self.pose)
        fade = self._fade
        if fade is not None:
            fade.elapsed += dt
            fade.time = self._wrap(fade.time + step, fade.sampler)
            if fade.elapsed >= fade.duration:
                self._fade = None
            else:
                self._fade_pose.copy_from(self._rest)
                fade.sampler.sample(fade.time, self._fade_pose)
                blend_poses(self._fade_pose, self.pose, fade.elapsed / fade.duration, self.pose)
        self.skeleton.pose_world(self.pose)

    def _wrap(self, time: float, sampler: ClipSampler | None) -> float:
        if sampler is None or sampler.duration <= 0:
            return time
        if self.loop:
            return time % sampler.duration
        return min(max(time, 0.0), sampler.duration)


def animate(app: App) -> None:
    """The ANIMATION-stage system: advance every ``Animator`` by this frame's ``dt``."""
    dt = app.time.dt
    with app.use_world():
        for _, animator in esper.get_component(Animator):
            animator.advance(dt)


class AnimPlugin(Plugin):
    """CPU animation: samples clips and poses skeletons each frame (``Animator`` components)."""

    name = "anim"
    distribution = "sinewy-anim"

    @hookimpl
    def sinewy_build(self, app: App) -> None:
        """Add the animation system to the ANIMATION stage."""
        app.add_system(animate, Stage.ANIMATION)

    @hookimpl
    def sinewy_cli_commands(self, subparsers: argparse._SubParsersAction) -> None:
        """Add ``sinewy anim pose`` (also ``sinewy-anim pose``)."""
        from sinewy.anim.cli import DESCRIPTION, add_commands  # the CLI reads assets and OBJ

        add_plugin_commands(subparsers, "anim", DESCRIPTION, add_commands)
