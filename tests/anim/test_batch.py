"""The batched pass and the Animator API, against plain per-character reference playback:
many characters of two hierarchies over several frames with animators added, removed, switched
with crossfades and sped up; one decode per clip shared by every player; a fixed number of
sampling and world calls per frame whatever the character count; a pose valid at once."""

from __future__ import annotations

import esper
import numpy as np
import pytest
from playback_reference import blend_reference, pose_reference, same_rotations, world_reference
from sinewy.anim import Animator, AnimError, AnimPlugin, PoseBatch, decoded
from sinewy.core.app import App
from sinewy.core.assets import Asset
from sinewy.core.assets.synthetic import synthetic_asset
from sinewy.core.math import WorldPass
from sinewy.core.tracks import ChannelKeys, DecodedClip

DT = 1 / 30


class Clock:
    """What an animator's clock should read: simple code beside the Animator."""

    def __init__(self, asset: Asset, clip: int | None, time: float = 0.0, speed: float = 1.0,
                 loop: bool = True) -> None:
        self.asset, self.clip, self.speed, self.loop = asset, clip, speed, loop
        self.time = self.wrap(time, clip)
        self.fade: tuple[int | None, float, float, float] | None = None  # clip, t, length, done

    def wrap(self, time: float, clip: int | None) -> float:
        if clip is None:
            return time
        duration = self.asset.clips[clip].duration
        return time % duration if self.loop else min(max(time, 0.0), duration)

    def play(self, clip: int | None, crossfade: float, time: float = 0.0) -> None:
        self.fade = (self.clip, self.time, crossfade, 0.0) if crossfade > 0 else None
        self.clip, self.time = clip, self.wrap(time, clip)

    def step(self, dt: float) -> None:
        self.time = self.wrap(self.time + dt * self.speed, self.clip)
        if self.fade is not None:
            clip, time, length, done = self.fade
            done += dt
            self.fade = None if done >= length else (
                clip, self.wrap(time + dt * self.speed, clip), length, done)

    def world(self) -> np.ndarray:
        pose = pose_reference(self.asset, self.clip, self.time)
        if self.fade is not None:
            clip, time, length, done = self.fade
            pose = blend_reference(pose_reference(self.asset, clip, time), pose, done / length)
        return world_reference(self.asset, pose)


@pytest.fixture(scope="module")
def assets() -> tuple[Asset, Asset]:
    return (synthetic_asset(vertices=30, bones=12, keys=900, clips=3, seed=3),
            synthetic_asset(vertices=30, bones=7, keys=300, clips=2, seed=8))


def test_batched_pass_matches_each_character_over_frames(assets) -> None:
    big, small = assets
    app = App([AnimPlugin(skinning="cpu")], headless=True, fixed_dt=DT)
    live: dict[int, tuple[Animator, Clock]] = {}

    def add(asset: Asset, clip: int | None, time: float, speed: float = 1.0,
            loop: bool = True) -> int:
        animator = Animator.for_asset(asset, clip, time=time, speed=speed, loop=loop)
        entity = app.spawn(animator)
        live[entity] = (animator, Clock(asset, clip, time, speed, loop))
        return entity

    first = add(big, 0, 0.0)
    add(big, 1, 0.05, speed=1.5)
    add(small, 0, 0.1, loop=False)
    slow = add(small, 1, 0.2, speed=0.5)
    add(big, None, 0.0)
    for frame in range(14):
        if frame == 3:
            add(big, 2, 0.3)
            add(small, 0, 0.0, speed=2.0)
        if frame == 5:
            app.despawn(slow)
            del live[slow]
        if frame == 6:  # a crossfade by name part, then another before it ends (from a fade)
            animator, clock = live[first]
            animator.play(big.clips[2].name[-2:], crossfade=0.2)
            clock.play(2, 0.2)
        if frame == 8:
            animator, clock = live[first]
            animator.play(1, crossfade=0.1, time=0.05)
            clock.play(1, 0.1, 0.05)
            for animator, clock in live.values():
                animator.speed = clock.speed = 1.25
        if frame == 10:  # fade to the rest pose
            animator, clock = live[first]
            animator.play(None, crossfade=0.1)
            clock.play(None, 0.1)
        app.update()
        for animator, clock in live.values():
            clock.step(DT)
            assert animator.time == pytest.approx(clock.time, abs=1e-9)
            np.testing.assert_allclose(animator.world, clock.world(), atol=2e-4,
                                       err_msg=f"frame {frame}, {animator!r}")
    batch = app.resource(PoseBatch)
    with app.use_world():
        assert len(batch) == len(esper.get_component(Animator)) == 6


def test_a_clip_is_decoded_once_for_every_player(monkeypatch: pytest.MonkeyPatch) -> None:
    asset = synthetic_asset(vertices=20, bones=5, keys=200, clips=2, seed=21)
    calls = []
    original = DecodedClip.from_clip.__func__

    def counting(cls, clip):
        calls.append(clip.name)
        return original(cls, clip)

    monkeypatch.setattr(DecodedClip, "from_clip", classmethod(counting))
    app = App([AnimPlugin()], headless=True, fixed_dt=DT)
    animators = [Animator.for_asset(asset, "clip_1", time=0.01 * k) for k in range(40)]
    for animator in animators:
        app.spawn(animator)
    app.run(frames=3)
    assert len({a.time for a in animators}) == 40  # each keeps its own clock
    animators[0].play("clip_0", crossfade=0.05)
    animators[1].play(asset.clips[1])
    assert calls == ["clip_1", "clip_0"]
    shared = decoded(asset.clips[1])
    for keys in shared.channels:
        for array in (keys.frames, keys.values, keys.nodes):
            assert not array.flags.writeable
    with pytest.raises(ValueError):
        shared.rotation.values[0, 0] = 1.0
    assert all(a._clip is shared for a in animators[1:])


def test_one_pass_whatever_the_number_of_characters(assets, monkeypatch) -> None:
    """Sampling is one call per clip played (every channel's tracks at once) and world matrices
    one pass per hierarchy: the calls per frame do not grow with the characters."""
    big, _ = assets
    counts = {"sample": 0, "world": 0}
    sample, world = ChannelKeys.sample, WorldPass.run

    def counting_sample(self, *args, **kwargs):
        counts["sample"] += 1
        return sample(self, *args, **kwargs)

    def counting_world(self, *args, **kwargs):
        counts["world"] += 1
        return world(self, *args, **kwargs)

    monkeypatch.setattr(ChannelKeys, "sample", counting_sample)
    monkeypatch.setattr(WorldPass, "run", counting_world)
    per_frame = []
    for characters in (1, 30):
        batch = PoseBatch()
        for k in range(characters):
            batch.add(Animator.for_asset(big, k % 2, time=0.01 * k))
        counts.update(sample=0, world=0)
        for _ in range(5):
            batch.advance(DT)
        per_frame.append(dict(counts))
    assert per_frame[0]["world"] == per_frame[1]["world"] == 5
    assert per_frame[0]["sample"] == 5  # one clip played
    assert per_frame[1]["sample"] == 10  # two clips played, not 30 characters nor 3 channels


def test_the_pose_is_valid_as_soon_as_the_animator_exists(assets) -> None:
    big, _ = assets
    playing = Animator(big.nodes, big.clips, 1, time=0.13)
    np.testing.assert_allclose(playing.world, world_reference(big, pose_reference(big, 1, 0.13)),
                               atol=2e-4)
    resting = Animator(big.nodes)
    np.testing.assert_allclose(resting.world, world_reference(big, pose_reference(big, None, 0)),
                               atol=1e-5)
    assert not np.allclose(resting.world, 0)
    app = App([AnimPlugin()], headless=True)
    app.spawn(playing)
    assert same_rotations(playing.pose.rotation,
                          pose_reference(big, 1, 0.13).rotation).min() > 1 - 1e-6


def test_play_takes_a_clip_a_name_a_part_or_an_index(assets) -> None:
    big, _ = assets
    animator = Animator.for_asset(big)
    assert animator.clip is None
    for selector, index in (("clip_2", 2), ("P_1", 1), (0, 0), ("2", 2), (big.clips[1], 1)):
        animator.play(selector)
        assert animator.clip is big.clips[index]
    with pytest.raises(AnimError, match=r"Animator.play: no clip matches 'jump' \(clips: "
                                        r"'clip_0', 'clip_1', 'clip_2'\)"):
        animator.play("jump")
    with pytest.raises(AnimError, match="several clips"):
        animator.play("clip")
    with pytest.raises(AnimError, match=r"index 7 out of range \(0..2\)"):
        animator.play(7)
    with pytest.raises(ValueError, match="crossfade -1"):
        animator.play(0, crossfade=-1)
    with pytest.raises(AnimError, match="no clips to choose from"):
        Animator(big.nodes).play("walk")


def test_a_clip_of_a_bigger_hierarchy_is_refused(assets) -> None:
    big, small = assets
    with pytest.raises(AnimError, match="out of range"):
        Animator(small.nodes, big.clips, 0)
