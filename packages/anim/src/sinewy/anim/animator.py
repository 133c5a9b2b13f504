"""The ``Animator`` component: plays clips on one node hierarchy, with crossfades.

An Animator keeps only its clock (clip, time, speed, a fade) and its rows of a ``PoseBatch``:
its own batch until an App's animation system adopts it into the App's, where every playing
character is sampled and posed in one pass. Its pose is valid from the start (the rest pose, or
its clip at ``time``). Its blend channel ``weights`` (blend shapes, the asset's numbering) are
sampled from the clip's weight tracks with the pose, crossfaded linearly.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from sinewy.core.assets import Asset, Clip, Nodes
from sinewy.core.morph import rest_weights, sample_weights
from sinewy.core.tracks import DecodedClip

from .batch import PoseBatch
from .clips import AnimError, decoded, find_clip
from .pose import Skeleton
from .sampling import Pose


@dataclass
class _Fade:
    """The clip being faded out (None: the rest pose): its time, the fade's length and how far
    it has gone."""

    clip: DecodedClip | None
    time: float
    duration: float
    source: Clip | None = None
    elapsed: float = 0.0

    @property
    def weight(self) -> float:
        """How far the new clip has taken over (0..1)."""
        return min(self.elapsed / self.duration, 1.0)


class Animator:
    """Plays ``clips`` on the hierarchy ``nodes``: ``play`` a clip (a ``Clip``, a name, a unique
    part of one, or an index, as ``sinewy-anim --clip`` takes them), optionally crossfading.

    ``speed`` scales time; ``loop`` wraps at the clip's end (else it holds). ``pose`` (local TRS),
    ``world`` (model-space matrices ``(N, 4, 4)``) and ``weights`` (blend channel weights
    ``(C,)``, from ``rest_weights``: the un-animated ones, none by default) are those of the
    last posed frame.
    """

    def __init__(self, nodes: Nodes, clips: Sequence[Clip] = (),
                 clip: Clip | str | int | None = None, *, time: float = 0.0,
                 speed: float = 1.0, loop: bool = True,
                 rest_weights: np.ndarray | None = None) -> None:
        self.skeleton = Skeleton(nodes)
        self.rest_weights = np.zeros(0, np.float32) if rest_weights is None else \
            np.array(rest_weights, np.float32).reshape(-1)
        self.weights = self.rest_weights.copy()
        self._fade_weights = self.rest_weights.copy()
        self.clips = list(clips)
        self.speed = float(speed)
        self.loop = bool(loop)
        self._clip_object: Clip | None = None
        self._clip: DecodedClip | None = None
        self._fade: _Fade | None = None
        self._batch: PoseBatch | None = None
        self.time = float(time)
        if clip is not None:
            self._start(self._resolve(clip), self.time)
        PoseBatch().add(self)  # posed now: valid before the first frame

    @property
    def speed(self) -> float:
        """The factor on time (0 holds the pose, negative plays backwards)."""
        return self._speed

    @speed.setter
    def speed(self, value: float) -> None:
        speed = float(value)
        if not np.isfinite(speed):  # NaN would make the character vanish, silently
            raise ValueError(f"Animator: speed {value!r}: expected a finite number")
        self._speed = speed

    @classmethod
    def for_asset(cls, asset: Asset, clip: Clip | str | int | None = None,
                  **options: float | bool) -> Animator:
        """An animator over ``asset``'s nodes, clips and blend channels, playing ``clip`` (None:
        rest pose)."""
        return cls(asset.nodes, asset.clips, clip, rest_weights=rest_weights(asset), **options)

    @property
    def clip(self) -> Clip | None:
        """The clip playing (None: the rest pose)."""
        return self._clip_object

    @property
    def duration(self) -> float:
        """The playing clip's duration (s), 0 without one."""
        return 0.0 if self._clip is None else self._clip.duration

    @property
    def batch(self) -> PoseBatch:
        """The batch whose rows hold this animator's pose (its own, or the App's)."""
        assert self._batch is not None
        return self._batch

    @property
    def fading(self) -> bool:
        """Whether a crossfade is under way."""
        return self._fade is not None

    @property
    def pose(self) -> Pose:
        """The local TRS of every node (views of this animator's batch rows)."""
        return Pose(*self._batch.pose_of(self))

    @property
    def world(self) -> np.ndarray:
        """Model-space matrices ``(N, 4, 4)`` of every node in the last posed frame."""
        return self._batch.world_of(self)

    def play(self, clip: Clip | str | int | None, *, crossfade: float = 0.0,
             time: float = 0.0) -> None:
        """Switch to ``clip`` (None: the rest pose) at ``time`` s, blending from the current
        clip over ``crossfade`` s. The new pose shows from the next posed frame."""
        if not np.isfinite(crossfade) or crossfade < 0:
            raise ValueError(f"Animator.play: crossfade {crossfade!r}: expected seconds >= 0")
        target = None if clip is None else self._resolve(clip)
        self._fade = _Fade(self._clip, self.time, float(crossfade), self._clip_object) \
            if crossfade > 0 else None
        self._start(target, float(time))

    def advance(self, dt: float) -> None:
        """Move this animator's clock by ``dt`` s and pose its batch (the App's animation
        system does this for every animator each frame)."""
        self._batch.advance(dt, [self])

    def _resolve(self, clip: Clip | str | int) -> Clip:
        if isinstance(clip, Clip):
            return clip
        try:
            return find_clip(self.clips, clip)
        except AnimError as error:
            raise AnimError(f"Animator.play: {error}") from None

    def _start(self, clip: Clip | None, time: float) -> None:
        keys = None if clip is None else decoded(clip)
        if keys is not None and keys.max_node >= len(self.skeleton):
            raise AnimError(f"clip {clip.name!r}: track node {keys.max_node} out of range "
                            f"(the hierarchy has {len(self.skeleton)} nodes)")
        if clip is not None and len(clip.weight_channel) and \
                int(clip.weight_channel.max()) >= len(self.weights):
            raise AnimError(f"clip {clip.name!r}: weight track of blend channel "
                            f"{int(clip.weight_channel.max())}, but the animator has "
                            f"{len(self.weights)} channels (Animator.for_asset gives them)")
        self._clip_object, self._clip = clip, keys
        self.time = self._wrap(time, keys)
        if self._batch is not None:
            self._batch.changed()

    def _step(self, dt: float) -> None:
        step = dt * self.speed
        self.time = self._wrap(self.time + step, self._clip)
        fade = self._fade
        if fade is not None:
            fade.elapsed += dt
            fade.time = self._wrap(fade.time + step, fade.clip)
            if fade.elapsed >= fade.duration:
                self._fade = None
                self._batch.changed()

    def _pose_weights(self) -> None:
        """Sample the blend channel weights of this frame (the batch calls it with the pose)."""
        if not len(self.weights):
            return
        self.weights[:] = self.rest_weights
        if self._clip_object is not None:
            sample_weights(self._clip_object, self.time, self.weights)
        fade = self._fade
        if fade is not None:
            old = self._fade_weights
            old[:] = self.rest_weights
            if fade.source is not None:
                sample_weights(fade.source, fade.time, old)
            self.weights -= old
            self.weights *= fade.weight
            self.weights += old

    def _wrap(self, time: float, clip: DecodedClip | None) -> float:
        if clip is None or clip.duration <= 0:
            return time
        if self.loop:
            return time % clip.duration
        return min(max(time, 0.0), clip.duration)

    def __repr__(self) -> str:
        name = None if self._clip is None else self._clip.name
        return f"Animator({name!r}, time={self.time:.3f}, speed={self.speed:g})"
