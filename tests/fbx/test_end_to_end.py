"""The whole chain: FBX -> .snw (top-4 influences, reduced and quantised clips) -> load_asset ->
sample the stored tracks -> pose -> skin, against the authoring tool's reference frames."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fbx_playback import read_obj, world_matrices
from sinewy.core.assets import Asset, load_asset
from sinewy.core.tracks import sample_track
from sinewy.fbx.convert import convert_file

CASES = [
    ("ufbx/maya_kenney_character_7700_binary.fbx", "maya_kenney_character_9.obj", "", 9, 24),
    ("ufbx/maya_game_sausage_7500_binary_combined.fbx", "maya_game_sausage_deform_8.obj",
     "deform", 48, 24),
    ("ufbx/max7_skin_5000_binary.fbx", "max7_skin_5.obj", "", 5, 30),
]


def pose(asset: Asset, clip_index: int, frame: float) -> tuple[np.ndarray, ...]:
    """Local TRS of every node at ``frame`` (in samples): rest pose where no track."""
    nodes = asset.nodes
    channels = [nodes.translation.astype(np.float64).copy(),
                nodes.rotation.astype(np.float64).copy(), nodes.scale.astype(np.float64).copy()]
    clip = asset.clips[clip_index]
    for k in range(clip.track_count):
        frames, values = clip.decode_track(k)
        channel = int(clip.track_channel[k])
        channels[channel][clip.track_node[k]] = sample_track(frames, values, np.array([frame]),
                                                             rotation=channel == 1)[0]
    return tuple(channels)


@pytest.mark.parametrize(("fbx", "obj", "stack", "frame", "fps"), CASES,
                         ids=[c[1].removesuffix(".obj") for c in CASES])
def test_converted_asset_matches_reference(fbx_dir: Path, tmp_path: Path, fbx: str, obj: str,
                                           stack: str, frame: int, fps: int) -> None:
    out = tmp_path / "asset.snw"
    report = convert_file(fbx_dir / fbx, out, corner_map=True)
    asset = load_asset(out)
    index = next(i for i, c in enumerate(asset.clips) if stack in c.name)
    clip = asset.clips[index]
    at = min((frame / fps - clip.start_time) * clip.sample_rate,
             round(clip.duration * clip.sample_rate))
    world = world_matrices(asset.nodes.parents, *pose(asset, index, at))
    to_source = np.linalg.inv(np.asarray(asset.metadata["source_to_engine"], np.float64))
    reference, directives = read_obj(fbx_dir / "ufbx" / obj)
    mesh, skin = asset.meshes[0], asset.skins[0]
    palette = world[skin.bones] @ skin.inverse_bind.astype(np.float64)
    p = np.c_[mesh.positions.astype(np.float64), np.ones(len(mesh.positions))]
    skinned = np.einsum("vm,vmij,vj->vi", skin.weights.astype(np.float64),
                        palette[skin.joints], p)[mesh.corner_vertices, :3]
    expected = reference[next(g for g in reference if g.split("_")[0] == mesh.name
                              or g == mesh.name)]
    posed = skinned @ to_source[:3, :3].T
    if "bad_order" in directives:  # compare as nearest-point sets
        gap = np.linalg.norm(posed[:, None] - expected[None], axis=2).min(axis=1).max()
    else:
        gap = np.linalg.norm(posed - expected, axis=1).max()
    gap_mm = gap * 1000 * asset.metadata["source_unit_metres"]
    assert report["clips"][index]["max_error_mm"] <= 0.1
    # The reduction bound is 0.1 mm at virtual vertices 3 cm from each joint; skin vertices lie
    # further out, so allow a few times that.
    assert gap_mm < 0.25, gap_mm  # measured: 0.06, 0.001, 0.015 mm
