"""The adapter's raw scene, played back (parent @ T @ R @ S, blend shapes, linear blend skinning
over all influences), against the reference frames the authoring tools exported (.obj beside
the FBX), with the ``transform_skin`` directive applied as the reference says."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import reference_frames
from fbx_playback import posed_corners, world_matrices
from sinewy.fbx.adapter import extract
from sinewy.offline.scene import RawScene
from sinewy.offline.worker import IsolatedWorker

FEATURES_DIR = Path(__file__).resolve().parents[2].parent / "shared" / "assets" / "fbx-features"

CASES = [
    # (fbx, obj, stack substring or None for rest, frame)
    ("ufbx/maya_kenney_character_7700_binary.fbx", "maya_kenney_character_4.obj", "", 4),
    ("ufbx/maya_kenney_character_7700_binary.fbx", "maya_kenney_character_9.obj", "", 9),
    ("ufbx/blender_279_sausage_7400_binary.fbx", "blender_279_sausage_base_0.obj", "Base", 0),
    ("ufbx/blender_279_sausage_7400_binary.fbx", "blender_279_sausage_spin_15.obj", "Spin", 15),
    ("ufbx/blender_279_sausage_6100_ascii.fbx", "blender_279_sausage_wiggle_20.obj", "Wiggle", 20),
    ("ufbx/maya_game_sausage_7500_binary_combined.fbx", "maya_game_sausage_spin_7.obj", "spin",
     27),
    ("ufbx/maya_game_sausage_6100_binary_combined.fbx", "maya_game_sausage_deform_15.obj",
     "deform", 55),
    ("ufbx/max7_skin_5000_binary.fbx", "max7_skin_15.obj", "", 15),
    ("ufbx/max2009_cube_anim_5800_binary.fbx", "max2009_cube_anim_45.obj", "", 45),
    ("ufbx/maya_pivots_7500_ascii.fbx", "maya_pivots.obj", None, 0),
    ("ufbx/maya_pivot_offset_7700_binary.fbx", "maya_pivot_offset_12.obj", "", 12),
    ("ufbx/maya_child_pivots_7700_ascii.fbx", "maya_child_pivots_6.obj", "", 6),
    ("ufbx/maya_zero_scale_pivot_7700_binary.fbx", "maya_zero_scale_pivot_12.obj", "", 12),
    ("ufbx/maya_rotation_order_7500_binary.fbx", "maya_rotation_order.obj", None, 0),
    ("ufbx/maya_cube_7100_binary.fbx", "maya_cube.obj", None, 0),
    ("ufbx/blender_282_suzanne_7400_binary.fbx", "blender_282_suzanne.obj", None, 0),
]
# The feature cases (../fbx-features): blend shapes with in-betweens (a stack from frame 1), a
# Maya skin moved and animated after binding.
FEATURES = [
    *(("ufbx/maya_blend_inbetween_7500_binary.fbx", f"maya_blend_inbetween_{f}.obj", "", f)
      for f in (1, 30, 60, 65, 71, 80, 89, 120)),
    *(("ufbx/maya_transformed_skin_7700_ascii.fbx", f"maya_transformed_skin_{f}.obj", "", f)
      for f in (0, 4, 8)),
    ("ufbx/maya_transformed_skin_6100_binary.fbx", "maya_transformed_skin_4.obj", "", 4),
]


@pytest.fixture(scope="module")
def scenes(fbx_dir: Path) -> dict[str, RawScene]:
    """Each file read once, in one persistent isolated reader."""
    folders = {case[0]: fbx_dir for case in CASES}
    folders |= {case[0]: FEATURES_DIR for case in FEATURES}
    with IsolatedWorker() as worker:
        yield {name: worker.call(extract, str(folder / name), label=name)
               for name, folder in sorted(folders.items()) if folder.is_dir()}


@pytest.mark.parametrize(("fbx", "obj", "stack", "frame"), CASES + FEATURES,
                         ids=[c[1].removesuffix(".obj") for c in CASES + FEATURES])
def test_matches_reference_frame(fbx_dir: Path, scenes: dict[str, RawScene], fbx: str, obj: str,
                                 stack: str | None, frame: int) -> None:
    if fbx not in scenes:
        pytest.skip(f"shared FBX feature cases not found at {FEATURES_DIR}")
    raw = scenes[fbx]
    folder = FEATURES_DIR if (fbx, obj, stack, frame) in FEATURES else fbx_dir
    reference = reference_frames.read_obj(folder / "ufbx" / obj)
    directives = reference.directives
    tolerance = reference.tolerance
    weights = None
    if stack is None:
        world = world_matrices(raw.nodes.parents, raw.nodes.translation, raw.nodes.rotation,
                               raw.nodes.scale)
    else:
        clip = next(c for c in raw.clips if stack in c.name)
        fps = 30.0 if fbx.startswith("ufbx/max") else 24.0
        # After the clip's last frame the pose holds (the runtime's rule).
        f = min(round((frame / fps - clip.start_time) * clip.sample_rate), len(clip.rotation) - 1)
        world = world_matrices(raw.nodes.parents, clip.translation[f], clip.rotation[f],
                               clip.scale[f])
        weights = clip.weights[f]
    to_source = np.linalg.inv(np.asarray(raw.metadata["source_to_engine"], dtype=np.float64))
    scale = float(directives.get("position_scale", 1.0))
    compared = 0
    for index, mesh in enumerate(raw.meshes):
        key = next((g for g in reference.groups
                    if g == mesh.name or g.split("_")[0] == mesh.name), None)
        if key is None:
            continue
        posed = posed_corners(raw, index, world, weights,
                              transform_skin=reference.transform_skin) @ to_source[:3, :3].T
        expected = reference.groups[key]
        assert posed.shape == expected.shape, mesh.name
        if "bad_order" in directives:
            gap = np.linalg.norm(posed[:, None] - expected[None], axis=2).min(axis=1)
        else:
            gap = np.linalg.norm(posed - expected, axis=1)
        assert gap.max() * scale <= tolerance * 1.01, (mesh.name, gap.max())
        compared += 1
    assert compared, f"no mesh of {fbx} matched a group of {obj}: {sorted(reference.groups)}"
