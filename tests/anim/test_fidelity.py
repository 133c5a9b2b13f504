"""Converted without key reduction or quantisation and played back through the runtime
(``ClipSampler`` and blend weights -> ``Skeleton`` -> blend shapes -> skinning with numpy, as
``sinewy-anim pose``, and ``Animator`` -> GPU world, palette and mixer passes with the blend
shapes), every reference frame of the shared FBX files (``fbx/`` and the feature cases of
``fbx-features/``) matches the authoring tool's .obj per polygon corner, in source space, at its
tolerance, with the stack's start time honoured, on both paths."""

from __future__ import annotations

from pathlib import Path

import pytest
from reference_frames import ReferenceFrame, corner_errors, read_obj, reference_frames
from sinewy.anim.cli import find_clip, pose_asset, to_source_space

ASSETS = Path(__file__).resolve().parents[2].parent / "shared" / "assets"
FOLDERS = [ASSETS / "fbx", ASSETS / "fbx-features"]
FRAMES = [f for folder in FOLDERS if folder.is_dir() for f in reference_frames(folder)]


def test_reference_frames_found(fbx_dir: Path, features_dir: Path) -> None:
    assert len(FRAMES) >= 39 + 28, [f.id for f in FRAMES]
    assert any(f.stack for f in FRAMES) and any(f.stack is None for f in FRAMES)
    features = {f.fbx.name for f in FRAMES if f.fbx.is_relative_to(features_dir)}
    assert {"maya_blend_inbetween_7500_binary.fbx", "maya_transformed_skin_7700_ascii.fbx",
            "maya_transformed_skin_6100_binary.fbx"} <= features


@pytest.mark.parametrize("path", ["cpu", "gpu"])
@pytest.mark.parametrize("frame", FRAMES, ids=[f.id for f in FRAMES])
def test_matches_reference(fbx_dir: Path, converted, frame: ReferenceFrame, path: str) -> None:
    asset = converted(frame.fbx, max_error_mm=0.0, quantise=False)
    reference = read_obj(frame.obj)
    clip = None
    time = 0.0
    if frame.stack is not None:
        clip = find_clip(asset, frame.stack or None, source=frame.fbx.name)
        time = frame.time - clip.start_time
    positions = to_source_space(asset, pose_asset(asset, clip, time, gpu=path == "gpu"))
    errors = corner_errors(asset, positions, reference)
    assert errors, f"no mesh of {frame.fbx.name} matches a group of {frame.obj.name}"
    worst = max(errors.values())
    assert worst <= reference.tolerance, (frame.id, errors)
