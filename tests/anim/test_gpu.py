"""GPU skinning (world, palette and mixer compute passes) against the numpy path: every shared
animated asset, several characters at their own times in one stream, 4 and 8 influences; the
compact stream's normals and weights; the world pass by depth level."""

from __future__ import annotations

from pathlib import Path

import moderngl
import numpy as np
import pytest
from sinewy.anim import Animator, MeshSkinner, PoseBatch
from sinewy.anim.gpu import GpuSkinning, octahedral, unorm_weights
from sinewy.anim.stream import SkinnedMeshes
from sinewy.core.assets import Asset
from sinewy.core.assets.synthetic import synthetic_asset
from sinewy.fbx.convert import convert_file
from sinewy.render.assets import LoadedAsset
from sinewy.render.submesh import MeshData, VertexSlot

FBX_DIR = Path(__file__).resolve().parents[2].parent / "shared" / "assets" / "fbx"
ANIMATED = sorted(
    str(p.relative_to(FBX_DIR)) for p in FBX_DIR.rglob("*.fbx")
    if p.name.startswith(("maya_kenney", "blender_279_sausage", "maya_game_sausage",
                          "max7_skin", "max2009_cube_anim", "maya_slime", "maya_pivot_offset",
                          "maya_child_pivots", "maya_zero_scale_pivot", "blender_293_barbarian",
                          "animation_with_skeleton", "huesitos", "mixamo", "Idle"))
) if FBX_DIR.is_dir() else []


def characters(asset: Asset, count: int) -> tuple[PoseBatch, list[Animator]]:
    """``count`` animators cycling through the clips, each at its own time, in one batch."""
    batch = PoseBatch(compute_world=True)
    animators = []
    for k in range(count):
        clip = k % len(asset.clips) if asset.clips else None
        duration = asset.clips[clip].duration if clip is not None else 0.0
        animator = Animator.for_asset(asset, clip, time=duration * (k + 0.37) / count)
        batch.add(animator)
        animators.append(animator)
    batch.pose()
    return batch, animators


def gpu_against_cpu(ctx: moderngl.Context, asset: Asset, count: int) -> tuple[float, float]:
    """The largest position gap relative to the model's size, and the largest normal angle
    (radians), of the GPU stream against the numpy path for ``count`` characters."""
    batch, animators = characters(asset, count)
    stream = GpuSkinning(ctx)
    loaded = LoadedAsset(Path("x.snw"), asset, [MeshData(m) for m in asset.meshes])
    instances = [SkinnedMeshes(loaded, a, [VertexSlot(stream) for _ in asset.meshes])
                 for a in animators]
    stream.layout(batch, instances)
    stream.run(batch)
    skinner = MeshSkinner(asset)
    positions, normals = skinner.outputs()
    rest = np.concatenate(skinner.skin(Animator(asset.nodes).world, positions))
    size = float(np.linalg.norm(rest.max(axis=0) - rest.min(axis=0)))
    gap = angle = 0.0
    for instance in instances:
        skinner.skin(instance.animator.world, positions, normals, instance.animator.weights)
        for (p, n), want_p, want_n in zip(stream.read(instance), positions, normals,
                                          strict=True):
            gap = max(gap, float(np.linalg.norm(p - want_p, axis=1).max(initial=0)))
            cos = np.clip(np.sum(n * want_n, axis=1), -1, 1)
            angle = max(angle, float(np.arccos(cos).max(initial=0)))
    stream.release()
    return gap / size, angle


@pytest.mark.parametrize("name", ANIMATED)
def test_gpu_matches_cpu_on_every_shared_animated_asset(ctx, converted, fbx_dir: Path,
                                                        name: str) -> None:
    relative, angle = gpu_against_cpu(ctx, converted(fbx_dir / name), 3)
    assert relative <= 1e-4, relative
    assert angle <= 2e-3, angle  # octahedral snorm16 normals, blended in float32


TRANSFORMED_SKINS = [f"ufbx/maya_transformed_skin_{v}.fbx" for v in
                     ("6100_ascii", "6100_binary", "7700_ascii", "7700_binary")]


@pytest.mark.parametrize("name", TRANSFORMED_SKINS)
def test_gpu_matches_cpu_on_skins_moved_after_binding(ctx, converted, features_dir: Path,
                                                     name: str) -> None:
    """The Maya skins moved after binding carry ``skin_to_node``: both paths must apply it
    (the CPU path's own use of it is checked against Maya's frames in test_fidelity)."""
    asset = converted(features_dir / name)
    assert any(m.skin_to_node is not None for m in asset.meshes)
    relative, angle = gpu_against_cpu(ctx, asset, 3)
    assert relative <= 1e-4, relative
    assert angle <= 2e-3, angle


def test_eight_influences_on_the_gpu(ctx, fbx_dir: Path, tmp_path: Path) -> None:
    from sinewy.core.assets import load_asset

    out = tmp_path / "eight.snw"
    convert_file(fbx_dir / "assimp" / "animation_with_skeleton.fbx", out, influences=8)
    asset = load_asset(out)
    assert asset.skins[0].influences == 8
    relative, angle = gpu_against_cpu(ctx, asset, 2)
    assert relative <= 1e-4 and angle <= 2e-3, (relative, angle)


@pytest.mark.parametrize("influences", [4, 8])
def test_synthetic_skins_and_many_characters(ctx, influences: int) -> None:
    asset = synthetic_asset(vertices=700, bones=30, keys=900, clips=2, influences=influences,
                            seed=influences)
    relative, angle = gpu_against_cpu(ctx, asset, 40)  # 40 characters, 12 chunks each
    # Random blends of up to 8 unrelated bones shrink the blended matrix, so the unorm16
    # weights' rounding turns a normal more than on a real skin (measured 4e-3 rad).
    assert relative <= 1e-4 and angle <= 1e-2, (relative, angle)


def test_the_world_pass_by_depth_level(ctx) -> None:
    """The GPU's world matrices (read back from its storage buffer) equal the CPU's for
    characters of two hierarchies in one batch, more of each than a work group takes (so the
    one dispatch's groups split them: 16 + 4)."""
    batch = PoseBatch(compute_world=True)
    assets = [synthetic_asset(vertices=20, bones=b, keys=200, clips=1, seed=b) for b in (9, 25)]
    animators = [Animator.for_asset(assets[k % 2], 0, time=0.02 * k) for k in range(40)]
    for animator in animators:
        batch.add(animator)
    batch.pose()
    stream = GpuSkinning(ctx)
    instances = []
    for animator in animators:
        asset = assets[0] if animator.skeleton.nodes is assets[0].nodes else assets[1]
        loaded = LoadedAsset(Path("x"), asset, [MeshData(m) for m in asset.meshes])
        instances.append(SkinnedMeshes(loaded, animator, [VertexSlot(stream)]))
    stream.layout(batch, instances)
    stream.run(batch)
    ctx.finish()
    rows = np.frombuffer(stream._gl["worlds"].read(), np.float32)[:len(batch.world) * 12]
    np.testing.assert_allclose(rows.reshape(-1, 3, 4), batch.world_matrices()[:, :3, :],
                               atol=1e-4)
    stream.release()


def octahedral_reference(packed: np.ndarray) -> np.ndarray:
    """Decode (as mixer.comp does), one normal at a time."""
    out = []
    for word in packed.tolist():
        x, y = (((word >> s) & 0xFFFF) for s in (0, 16))
        o = [max(-1.0, (c - 65536 if c >= 32768 else c) / 32767) for c in (x, y)]
        n = [o[0], o[1], 1 - abs(o[0]) - abs(o[1])]
        if n[2] < 0:
            n[0], n[1] = ((1 - abs(o[1])) * (1 if o[0] >= 0 else -1),
                          (1 - abs(o[0])) * (1 if o[1] >= 0 else -1))
        out.append(np.array(n) / np.linalg.norm(n))
    return np.array(out)


def test_octahedral_normals_and_unorm_weights() -> None:
    rng = np.random.default_rng(3)
    normals = rng.normal(size=(3000, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    normals[:6] = np.vstack([np.eye(3), -np.eye(3)])  # the axes, both signs
    decoded = octahedral_reference(octahedral(normals))
    angles = np.arccos(np.clip(np.sum(decoded * normals, axis=1), -1, 1))
    assert angles.max() < 1e-4, angles.max()  # 16-bit xyz components: up to 3e-5 rad, 6 bytes
    weights = rng.random((500, 8))
    weights[:100, 3:] = 0
    weights /= weights.sum(axis=1, keepdims=True)
    packed = unorm_weights(weights)
    assert packed.dtype == np.uint32 and (packed.sum(axis=1) == 65535).all()
    # rounding, plus what the rounding of the others left for the largest
    assert np.abs(packed / 65535 - weights).max() <= 0.5 * weights.shape[1] / 65535
    assert (packed[:100, 3:] == 0).all()
