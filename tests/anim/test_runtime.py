"""The CPU runtime against plain per-track, per-node reference code: sampling (lerp/slerp,
hold at the ends, forward cursor and seeks), world matrices by depth level, skinning."""

from __future__ import annotations

import numpy as np
import pytest
from playback_reference import (
    pose_reference,
    same_rotations,
    slerp_reference,
    world_reference,
)
from sinewy.anim.pose import Skeleton
from sinewy.anim.sampling import ClipSampler, Pose, blend_poses
from sinewy.anim.skinning import mesh_positions, skin_palette, skin_positions
from sinewy.core.assets import ROTATION, Asset
from sinewy.core.assets.synthetic import synthetic_asset
from sinewy.core.tracks import ChannelKeys


@pytest.fixture(scope="module")
def asset() -> Asset:
    return synthetic_asset(vertices=400, bones=12, keys=600, clips=2, seed=3)


@pytest.mark.parametrize("clip_index", [0, 1], ids=["float", "quantised"])
def test_sampling_matches_reference_forward_and_seeking(asset: Asset, clip_index: int) -> None:
    clip = asset.clips[clip_index]
    sampler = ClipSampler(clip, len(asset.nodes))
    rng = np.random.default_rng(1)
    forward = np.sort(rng.uniform(-0.1, clip.duration + 0.1, 60))
    seeks = rng.uniform(-0.1, clip.duration + 0.1, 30)
    for time in [*forward, *seeks, *forward[::7]]:
        got = sampler.sample(time, Pose.rest(asset.nodes))
        want = pose_reference(asset, clip_index, time)
        np.testing.assert_allclose(got.translation, want.translation, atol=1e-5)
        np.testing.assert_allclose(got.scale, want.scale, atol=1e-5)
        assert same_rotations(got.rotation, want.rotation).min() > 1 - 1e-6


def test_sampling_holds_before_and_after(asset: Asset) -> None:
    clip = asset.clips[0]
    sampler = ClipSampler(clip, len(asset.nodes))
    first = sampler.sample(-5.0, Pose.rest(asset.nodes))
    last = sampler.sample(clip.duration + 5.0, Pose.rest(asset.nodes))
    for k in range(clip.track_count):
        _, values = clip.decode_track(k)
        channel, node = int(clip.track_channel[k]), clip.track_node[k]
        for pose, value in ((first, values[0]), (last, values[-1])):
            got = pose.channel(channel)[node]
            if channel == ROTATION:  # q and -q are one rotation
                got = got * np.sign(np.dot(got, value))
            np.testing.assert_allclose(got, value, atol=1e-6)


def test_untracked_channels_keep_the_pose(asset: Asset) -> None:
    clip = asset.clips[0]
    keep = np.ones(len(asset.nodes), bool)
    keep[clip.track_node] = False
    pose = Pose.rest(asset.nodes)
    pose.translation[keep] = 7.0
    ClipSampler(clip, len(asset.nodes)).sample(0.3, pose)
    assert np.all(pose.translation[keep] == 7.0)


def test_bad_clip_for_hierarchy(asset: Asset) -> None:
    with pytest.raises(ValueError, match="out of range"):
        ClipSampler(asset.clips[0], 2)


def test_world_by_level_matches_parent_loop(asset: Asset) -> None:
    pose = ClipSampler(asset.clips[1], len(asset.nodes)).sample(0.4, Pose.rest(asset.nodes))
    pose.scale[:] = np.random.default_rng(2).uniform(0.5, 2.0, pose.scale.shape)
    world = Skeleton(asset.nodes).pose_world(pose)
    np.testing.assert_allclose(world, world_reference(asset, pose), atol=1e-4)


def test_skinning_is_the_weighted_sum(asset: Asset) -> None:
    pose = ClipSampler(asset.clips[0], len(asset.nodes)).sample(0.2, Pose.rest(asset.nodes))
    world = Skeleton(asset.nodes).pose_world(pose).astype(np.float64)
    skin, mesh = asset.skins[0], asset.meshes[0]
    palette = skin_palette(world, skin)
    got = skin_positions(palette, skin, mesh.positions)
    want = np.zeros_like(got)
    for v in range(len(mesh.positions)):
        p = np.append(mesh.positions[v], 1.0)
        for j in range(4):
            bone = skin.bones[skin.joints[v, j]]
            m = world[bone] @ skin.inverse_bind[skin.joints[v, j]]
            want[v] += skin.weights[v, j] * (m @ p)[:3]
    np.testing.assert_allclose(got, want, atol=1e-4)
    np.testing.assert_allclose(mesh_positions(asset, world)[0], want, atol=1e-4)


def test_unskinned_mesh_follows_its_node(asset: Asset) -> None:
    world = np.tile(np.eye(4, dtype=np.float32), (len(asset.nodes), 1, 1))
    world[asset.meshes[0].node, :3, 3] = (1.0, 2.0, 3.0)
    rigid = Asset(asset.nodes, asset.meshes, [], [])
    moved = mesh_positions(rigid, world)[0]
    np.testing.assert_allclose(moved, asset.meshes[0].positions + np.float32([1, 2, 3]),
                               atol=1e-6)


def test_blend_poses_ends_and_middle(asset: Asset) -> None:
    a = Pose.rest(asset.nodes)
    b = ClipSampler(asset.clips[0], len(asset.nodes)).sample(0.5, Pose.rest(asset.nodes))
    out = Pose.rest(asset.nodes)
    blend_poses(a, b, 0.0, out)
    assert same_rotations(out.rotation, a.rotation).min() > 1 - 1e-6
    blend_poses(a, b, 1.0, out)
    assert same_rotations(out.rotation, b.rotation).min() > 1 - 1e-6
    blend_poses(a, b, 0.5, out)
    np.testing.assert_allclose(out.translation, (a.translation + b.translation) / 2, atol=1e-6)
    for i in range(len(a.rotation)):
        ref = slerp_reference(a.rotation[i], b.rotation[i], 0.5)
        assert abs(np.dot(out.rotation[i], ref)) > 1 - 1e-6


def test_forward_playback_in_small_steps_uses_the_cursor(asset: Asset, monkeypatch) -> None:
    clip = asset.clips[1]
    sampler = ClipSampler(clip, len(asset.nodes))
    rotations = sampler.decoded.channels[ROTATION]
    seeks = 0
    original = ChannelKeys.seek

    def counting_seek(self: ChannelKeys, frame: float) -> np.ndarray:
        nonlocal seeks
        seeks += self is rotations
        return original(self, frame)

    monkeypatch.setattr(ChannelKeys, "seek", counting_seek)
    for time in np.arange(0.0, clip.duration, 1 / 240):
        got = sampler.sample(time, Pose.rest(asset.nodes))
        want = pose_reference(asset, 1, time)
        assert same_rotations(got.rotation, want.rotation).min() > 1 - 1e-6
    assert seeks == 0  # bound at frame 0, then one key at a time
