"""Skins of 4 and 8 influences per vertex: the CPU skinning against a plain per-vertex sum, and
files with more than 4 influences converted with ``--influences 8`` (every influence kept) or the
default 4 (the cost reported), played back through the runtime against the raw scene (the
adapter's extraction, ``world = parent @ T @ R @ S``, linear blend skinning over every
influence, float64)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from sinewy.anim.pose import Skeleton
from sinewy.anim.sampling import ClipSampler
from sinewy.anim.skinning import mesh_positions, skin_positions
from sinewy.core.assets import Asset, Skin, load_asset
from sinewy.core.morph import apply_morphs, sample_weights
from sinewy.fbx.adapter import read_scene
from sinewy.fbx.convert import convert_file
from sinewy.offline.scene import RawScene

# (file, most influences of a vertex, vertices with more than 4)
FILES = [("assimp/animation_with_skeleton.fbx", 6, 2879),
         ("ufbx/blender_293_barbarian_7400_binary.fbx", 5, 14)]


def reference_skinning(palette: np.ndarray, joints: np.ndarray, weights: np.ndarray,
                       positions: np.ndarray) -> np.ndarray:
    """One vertex at a time, one influence at a time (float64)."""
    out = np.zeros((len(positions), 3))
    for v, p in enumerate(positions.astype(np.float64)):
        for j, w in zip(joints[v], weights[v], strict=True):
            m = palette[j].astype(np.float64)
            out[v] += w * (m[:3, :3] @ p + m[:3, 3])
    return out


@pytest.mark.parametrize("width", [4, 8])
def test_skinning_matches_per_vertex_sum(width: int) -> None:
    rng = np.random.default_rng(width)
    vertices, bones = 300, 9
    palette = rng.normal(size=(bones, 4, 4)).astype(np.float32)
    palette[:, 3] = [0, 0, 0, 1]
    joints = rng.integers(0, bones, size=(vertices, width)).astype(np.uint16)
    weights = rng.random((vertices, width)).astype(np.float32)
    if width == 8:  # most vertices of a real 8-wide skin use 4 or fewer
        weights[rng.random(vertices) < 0.7, 4:] = 0
        weights[:3, 1:] = 0  # one bone only
    weights /= weights.sum(axis=1, keepdims=True)
    positions = rng.normal(size=(vertices, 3)).astype(np.float32)
    skin = Skin(0, joints, weights, np.arange(bones, dtype=np.int32),
                np.repeat(np.eye(4, dtype=np.float32)[None], bones, axis=0))
    got = skin_positions(palette, skin, positions)
    assert got.shape == (vertices, 3)
    np.testing.assert_allclose(got, reference_skinning(palette, joints, weights, positions),
                               rtol=1e-5, atol=1e-5)


def test_eight_wide_with_four_used_equals_four_wide() -> None:
    rng = np.random.default_rng(1)
    palette = rng.normal(size=(5, 4, 4)).astype(np.float32)
    joints = rng.integers(0, 5, size=(50, 4)).astype(np.uint16)
    weights = rng.random((50, 4)).astype(np.float32)
    weights /= weights.sum(axis=1, keepdims=True)
    positions = rng.normal(size=(50, 3)).astype(np.float32)
    bones, binds = np.arange(5, dtype=np.int32), np.zeros((5, 4, 4), np.float32)
    four = Skin(0, joints, weights, bones, binds)
    eight = Skin(0, np.c_[joints, joints[:, ::-1]], np.c_[weights, np.zeros_like(weights)],
                 bones, binds)
    np.testing.assert_array_equal(skin_positions(palette, eight, positions),
                                  skin_positions(palette, four, positions))


# ------------------------------------------------------------------------- converted files


def _quat_matrices(q: np.ndarray) -> np.ndarray:
    x, y, z, w = np.moveaxis(np.asarray(q, dtype=np.float64), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def raw_world(parents: np.ndarray, t: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """World matrices (float64) of local TRS: world = world[parent] @ T @ R @ S."""
    world = np.zeros((len(parents), 4, 4))
    world[:, :3, :3] = _quat_matrices(r) * np.asarray(s, dtype=np.float64)[:, None, :]
    world[:, :3, 3] = t
    world[:, 3, 3] = 1
    for i, parent in enumerate(parents):
        if parent >= 0:
            world[i] = world[parent] @ world[i]
    return world


def raw_positions(raw: RawScene, world: np.ndarray, weights: np.ndarray) -> list[np.ndarray]:
    """Every mesh posed from the raw scene at blend channel weights ``weights`` (blend shapes
    by the core kernel), skins blended over all their influences."""
    skins = {s.mesh: s for s in raw.skins}
    out = []
    channel = 0
    for index, mesh in enumerate(raw.meshes):
        positions = mesh.positions.astype(np.float64)
        if mesh.morph_targets is not None:
            count = mesh.morph_targets.channel_count
            positions, _ = apply_morphs(positions, None, mesh.morph_targets,
                                        weights[channel:channel + count])
            channel += count
        p = np.c_[positions, np.ones(len(positions))]
        skin = skins.get(index)
        if skin is None:
            matrix = world[mesh.node] @ mesh.geometry_to_node.astype(np.float64)
            out.append((p @ matrix.T)[:, :3])
        else:
            palette = world[skin.bones] @ skin.inverse_bind.astype(np.float64)
            blended = np.einsum("vm,vmij->vij", skin.weights.astype(np.float64),
                                palette[skin.joints])
            out.append(np.einsum("vij,vj->vi", blended, p)[:, :3])
    return out


def playback_gaps(asset: Asset, raw: RawScene) -> tuple[float, float]:
    """Largest vertex gap (engine metres) of the runtime against the raw scene over the rest
    pose and every frame of every clip; and the extent (bounding-box diagonal) at rest."""
    skeleton = Skeleton(asset.nodes)
    rest_weights = np.concatenate([np.zeros(0), *(m.morph_targets.channel_weights
                                                  for m in raw.meshes if m.morph_targets)])
    rest = raw_positions(raw, raw_world(raw.nodes.parents, raw.nodes.translation,
                                        raw.nodes.rotation, raw.nodes.scale), rest_weights)
    points = np.concatenate(rest)
    extent = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))
    ours = mesh_positions(asset, skeleton.pose_world(skeleton.rest_pose()))
    gap = max(float(np.abs(a - b).max(initial=0)) for a, b in zip(ours, rest, strict=True))
    for clip, raw_clip in zip(asset.clips, raw.clips, strict=True):
        sampler, pose = ClipSampler(clip, len(skeleton)), skeleton.rest_pose()
        for f in range(len(raw_clip.translation)):
            sampler.sample(f / raw_clip.sample_rate, pose)
            weights = sample_weights(clip, f / raw_clip.sample_rate, rest_weights.copy())
            ours = mesh_positions(asset, skeleton.pose_world(pose), weights)
            theirs = raw_positions(raw, raw_world(raw.nodes.parents, raw_clip.translation[f],
                                                  raw_clip.rotation[f], raw_clip.scale[f]),
                                   raw_clip.weights[f])
            gap = max([gap, *(float(np.linalg.norm(a - b, axis=1).max(initial=0))
                              for a, b in zip(ours, theirs, strict=True))])
    return gap, extent


@pytest.fixture(scope="module")
def conversions(fbx_dir: Path, tmp_path_factory: pytest.TempPathFactory):
    """``(file, influences) -> (asset, report, raw scene)``, lossless clips, converted once."""
    folder = tmp_path_factory.mktemp("influences")
    cache: dict[tuple[str, int], tuple[Asset, dict, RawScene]] = {}

    def get(name: str, influences: int) -> tuple[Asset, dict, RawScene]:
        if (name, influences) not in cache:
            out = folder / f"{Path(name).stem}-{influences}.snw"
            report = convert_file(fbx_dir / name, out, influences=influences, max_error_mm=0.0,
                                  quantise=False, detailed=True)
            cache[name, influences] = (load_asset(out), report, read_scene(fbx_dir / name))
        return cache[name, influences]

    return get


@pytest.mark.parametrize(("name", "most", "over_four"), FILES,
                         ids=[Path(f[0]).stem for f in FILES])
def test_eight_influences_match_the_raw_scene(conversions, name: str, most: int,
                                              over_four: int) -> None:
    asset, report, raw = conversions(name, 8)
    assert report["influences"]["max_per_vertex"] == most
    for skin, raw_skin in zip(asset.skins, raw.skins, strict=True):
        used = int(np.count_nonzero(raw_skin.weights, axis=1).max())
        assert skin.joints.shape == (len(raw_skin.weights), 8 if used > 4 else 4)
        np.testing.assert_allclose(skin.weights[:, :used], raw_skin.weights[:, :used],
                                   atol=1 / 65535)  # stored as unorm16
        assert (skin.weights[:, used:] == 0).all()
    assert all(m["vertices_cut"] == 0 for m in report["influences"]["meshes"])
    gap, extent = playback_gaps(asset, raw)
    assert gap <= 1e-4 * extent, (gap, extent)  # measured: 1.4e-7 and 6.0e-8 of the extent


@pytest.mark.parametrize(("name", "most", "over_four"), FILES,
                         ids=[Path(f[0]).stem for f in FILES])
def test_four_influences_report_their_cost(conversions, name: str, most: int,
                                           over_four: int) -> None:
    asset, report, raw = conversions(name, 4)
    assert all(s.joints.shape[1] == 4 for s in asset.skins)
    meshes = report["influences"]["meshes"]
    assert sum(m["vertices_cut"] for m in meshes) == over_four
    reported_mm = max(max(m["rest_mm"], m["clips_mm"]) for m in meshes)
    gap, extent = playback_gaps(asset, raw)
    assert gap > 1e-4 * extent  # beyond what --influences 8 meets (measured: 8.7e-3, 7.9e-4)
    # The reported cost is the runtime's gap against every influence (float32 noise aside).
    assert reported_mm == pytest.approx(gap * 1000, rel=1e-3, abs=1e-2)
