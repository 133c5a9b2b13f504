"""Key reduction and quantisation keep the bound on every shared animated file and on the
Mixamo motion capture, measured independently of the reducer: each converted clip is played
through the runtime sampler at every frame and compared, by the separate code of
``tests/clip_error.py``, with the raw keys the FBX reader baked (ACL's virtual-vertex error),
and its skinned vertices with those of the lossless conversion."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
from clip_error import frame_errors, skinned_gap
from clip_playback import played
from sinewy.core.assets import Asset
from sinewy.fbx.adapter import read_scene
from sinewy.offline.scene import RawScene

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
MIXAMO = ["mixamo/Idle.fbx", "mixamo/mixamo.fbx"]
BOUND_MM = 0.1
SKIN_BOUND_MM = 1.0


@pytest.fixture(scope="module")
def raw_scene() -> Callable[[Path], RawScene]:
    """``raw_scene(fbx)``: the scene as the reader bakes it (each file read once)."""
    cache: dict[Path, RawScene] = {}

    def read(fbx: Path) -> RawScene:
        if fbx not in cache:
            cache[fbx] = read_scene(fbx)
        return cache[fbx]

    return read


def _clip_errors_mm(asset: Asset, raw: RawScene) -> list[tuple[str, float]]:
    nodes = asset.nodes
    rest = (nodes.translation, nodes.rotation, nodes.scale)
    out = []
    for clip, raw_clip in zip(asset.clips, raw.clips, strict=True):
        reference = (raw_clip.translation, raw_clip.rotation, raw_clip.scale)
        error = frame_errors(nodes.parents, rest, reference, played(clip, asset.nodes)).max()
        out.append((clip.name, float(error) * 1000.0))
    return out


@pytest.mark.parametrize("name", ANIMATED)
def test_reduced_clips_within_bound(fbx_dir: Path, converted, raw_scene, name: str) -> None:
    reduced = converted(fbx_dir / name, max_error_mm=BOUND_MM, quantise=True)
    raw = raw_scene(fbx_dir / name)
    assert [c.name for c in reduced.clips] == [c.name for c in raw.clips] and raw.clips
    for clip_name, error in _clip_errors_mm(reduced, raw):
        assert error <= BOUND_MM, (name, clip_name, error)


@pytest.mark.parametrize("name", MIXAMO)
def test_motion_capture_within_bound_and_skin(fbx_dir: Path, converted, raw_scene,
                                              name: str) -> None:
    """The Mixamo clips: the virtual vertices within the bound, every skinned vertex (25k,
    every frame) within 1 mm of the lossless conversion's, at better than 15:1."""
    reduced = converted(fbx_dir / name)
    exact = converted(fbx_dir / name, max_error_mm=0.0, quantise=False)
    raw = raw_scene(fbx_dir / name)
    for clip_name, error in _clip_errors_mm(reduced, raw):
        assert error <= BOUND_MM, (name, clip_name, error)
    for clip, reference in zip(reduced.clips, exact.clips, strict=True):
        gap = skinned_gap(reduced, played(reference, exact.nodes), played(clip, reduced.nodes))
        assert gap * 1000.0 <= SKIN_BOUND_MM
        raw_bytes = clip.frames * len(reduced.nodes) * 10 * 4
        assert raw_bytes / clip.stored_bytes >= 15.0


def test_reduction_reduces(fbx_dir: Path, converted) -> None:
    """On a real character the default bound stores far fewer bytes than the lossless clip."""
    exact = converted(fbx_dir / ANIMATED[0], max_error_mm=0.0, quantise=False)
    reduced = converted(fbx_dir / ANIMATED[0])
    assert sum(c.stored_bytes for c in reduced.clips) < 0.1 * sum(
        c.stored_bytes for c in exact.clips)
