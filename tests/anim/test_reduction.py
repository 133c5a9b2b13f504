"""Key reduction and quantisation stay within the bound on every shared animated file, measured
through the runtime: both the unreduced (max_error_mm=0) and the default conversion are sampled
by ``ClipSampler`` at every frame, and their virtual vertices (3 cm from each node, model space)
compared."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from sinewy.anim.sampling import ClipSampler, Pose
from sinewy.core.assets import Asset, Clip
from sinewy.fbx.reduce import model_space_error

ANIMATED = [
    "ufbx/maya_kenney_character_7700_binary.fbx",
    "ufbx/blender_293_barbarian_7400_binary.fbx",
    "ufbx/blender_279_sausage_7400_binary.fbx",
    "ufbx/blender_279_sausage_6100_ascii.fbx",
    "ufbx/maya_game_sausage_7500_binary_combined.fbx",
    "ufbx/maya_game_sausage_6100_binary_combined.fbx",
    "ufbx/max7_skin_5000_binary.fbx",
    "ufbx/max2009_cube_anim_5800_binary.fbx",
    "ufbx/maya_slime_7500_ascii.fbx",
    "ufbx/maya_pivot_offset_7700_binary.fbx",
    "ufbx/maya_child_pivots_7700_ascii.fbx",
    "ufbx/maya_zero_scale_pivot_7700_binary.fbx",
    "assimp/huesitos.fbx",
    "assimp/animation_with_skeleton.fbx",
]
BOUND_MM = 0.1


def sample_every_frame(asset: Asset, clip: Clip) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Local TRS ``(F, N, ·)`` of ``clip`` at each of its frames, through the runtime sampler."""
    sampler = ClipSampler(clip, len(asset.nodes))
    frames = round(clip.duration * clip.sample_rate) + 1
    pose = Pose.rest(asset.nodes)
    out = ([], [], [])
    for f in range(frames):
        sampler.sample(f / clip.sample_rate, pose)
        for channel, values in zip(out, (pose.translation, pose.rotation, pose.scale),
                                   strict=True):
            channel.append(values.copy())
    t, r, s = (np.stack(c) for c in out)
    return t, r, s


@pytest.mark.parametrize("name", ANIMATED)
def test_reduced_clips_within_bound(fbx_dir: Path, converted, name: str) -> None:
    exact = converted(fbx_dir / name, max_error_mm=0.0, quantise=False)
    reduced = converted(fbx_dir / name, max_error_mm=BOUND_MM, quantise=True)
    assert [c.name for c in reduced.clips] == [c.name for c in exact.clips]
    assert exact.clips, name
    for reference, clip in zip(exact.clips, reduced.clips, strict=True):
        error = model_space_error(exact.nodes, sample_every_frame(exact, reference),
                                  sample_every_frame(reduced, clip)).max() * 1000.0
        assert error <= BOUND_MM, (name, clip.name, error)
        assert clip.key_offset[-1] <= reference.key_offset[-1]


def test_reduction_reduces(fbx_dir: Path, converted) -> None:
    """On a real character the default bound stores far fewer bytes than the lossless clip."""
    exact = converted(fbx_dir / ANIMATED[0], max_error_mm=0.0, quantise=False)
    reduced = converted(fbx_dir / ANIMATED[0])
    exact_bytes = sum(c.float_values.nbytes + c.quant_values.nbytes for c in exact.clips)
    reduced_bytes = sum(c.float_values.nbytes + c.quant_values.nbytes for c in reduced.clips)
    assert reduced_bytes < 0.5 * exact_bytes
    assert all(c.track_quantised.any() for c in reduced.clips)
