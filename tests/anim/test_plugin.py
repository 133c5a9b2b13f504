"""``AnimPlugin`` in an App: animators advance in the ANIMATION stage, loop, and crossfade."""

from __future__ import annotations

import numpy as np
from sinewy.anim import Animator, AnimPlugin
from sinewy.anim.sampling import ClipSampler, Pose
from sinewy.core.app import App
from sinewy.core.assets import Clip
from sinewy.core.assets.layout import TRACK_RECORD
from sinewy.core.assets.synthetic import synthetic_asset


def test_animator_advances_each_frame() -> None:
    asset = synthetic_asset(vertices=50, bones=5, keys=100, clips=2, seed=2)
    app = App([AnimPlugin], headless=True, fixed_dt=1 / 50)
    animator = Animator.for_asset(asset, 0)
    app.spawn(animator)
    app.run(frames=5)
    expected_time = (5 * (1 / 50)) % asset.clips[0].duration
    assert abs(animator.time - expected_time) < 1e-9
    pose = ClipSampler(asset.clips[0], len(asset.nodes)).sample(animator.time,
                                                               Pose.rest(asset.nodes))
    np.testing.assert_allclose(animator.pose.translation, pose.translation, atol=1e-6)
    assert not np.allclose(animator.world, 0.0)


def test_crossfade_blends_then_switches() -> None:
    asset = synthetic_asset(vertices=50, bones=5, keys=100, clips=2, seed=2)
    animator = Animator.for_asset(asset, 0, loop=False)
    animator.advance(0.1)
    animator.play(asset.clips[1], crossfade=0.2)
    animator.advance(0.1)  # halfway through the fade
    old = ClipSampler(asset.clips[0], len(asset.nodes)).sample(0.2, Pose.rest(asset.nodes))
    new = ClipSampler(asset.clips[1], len(asset.nodes)).sample(0.1, Pose.rest(asset.nodes))
    np.testing.assert_allclose(animator.pose.translation,
                               (old.translation + new.translation) / 2, atol=1e-5)
    animator.advance(0.15)  # fade done: only the new clip
    new = ClipSampler(asset.clips[1], len(asset.nodes)).sample(0.25, Pose.rest(asset.nodes))
    np.testing.assert_allclose(animator.pose.translation, new.translation, atol=1e-6)


def _still_clip(name: str = "still") -> Clip:
    """A clip with no tracks: every node holds its rest pose (what the converter writes for a
    stack whose channels all stay at rest)."""
    return Clip(name=name, duration=1.0, sample_rate=30.0, source_fps=30.0, start_time=0.0,
                frames=31, tracks=np.zeros(0, TRACK_RECORD), widths=np.zeros(0, np.uint8),
                bits=np.zeros(0, np.uint8))


def test_untracked_channels_of_the_next_clip_are_at_rest() -> None:
    """Channels a clip has no track for are at rest while it plays, whatever the previous clip
    (or the crossfade from it) left in the pose."""
    asset = synthetic_asset(vertices=50, bones=5, keys=100, clips=1, seed=2)
    rest = Pose.rest(asset.nodes)
    for crossfade in (0.0, 0.1):
        animator = Animator.for_asset(asset, 0)
        animator.advance(0.1)
        assert not np.allclose(animator.pose.translation, rest.translation)
        animator.play(_still_clip(), crossfade=crossfade)
        animator.advance(0.05)
        animator.advance(0.1)  # past any fade
        np.testing.assert_array_equal(animator.pose.translation, rest.translation)
        np.testing.assert_array_equal(animator.pose.rotation, rest.rotation)
        np.testing.assert_array_equal(animator.pose.scale, rest.scale)


def test_the_cpu_path_needs_only_core() -> None:
    """Without sinewy-render (blocked here) the CPU path imports and runs; what draws names
    the missing package."""
    import subprocess
    import sys

    code = """
import sys
sys.modules["sinewy.render"] = None  # as if sinewy-render were not installed
sys.modules["moderngl"] = None
import sinewy.anim as anim
from sinewy.core.app import App
from sinewy.core.assets.synthetic import synthetic_asset
asset = synthetic_asset(vertices=30, bones=4, keys=60, clips=1)
app = App([anim.AnimPlugin()], headless=True)
hero = anim.Animator.for_asset(asset, 0)
app.spawn(hero)
app.run(frames=3)
print("posed", hero.time > 0, anim.mesh_positions(asset, hero.world)[0].shape)
try:
    anim.spawn_asset
except ImportError as error:
    print(error)
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].startswith("posed True (")
    assert "sinewy.render" in lines[1]  # what draws names the missing package
