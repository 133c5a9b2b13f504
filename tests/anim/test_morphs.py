"""Blend shapes at runtime: the Animator's channel weights (sampled from the clip's weight
tracks, crossfaded), and the GPU mixer pass over several frames, characters added and removed,
against positions and normals computed here with plain numpy from the file's shapes (the shared
Maya case with in-between shapes at negative and fractional full weights, weights -1..2)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from sinewy.anim import Animator, PoseBatch
from sinewy.anim.gpu import GpuSkinning
from sinewy.anim.stream import CpuSkinning, SkinnedMeshes
from sinewy.core.assets import Asset
from sinewy.render.assets import LoadedAsset
from sinewy.render.submesh import MeshData, VertexSlot

BLEND = "ufbx/maya_blend_inbetween_7500_binary.fbx"


@pytest.fixture(scope="module")
def blend(features_dir: Path, converted) -> Asset:
    asset = converted(features_dir / BLEND, max_error_mm=0.0, quantise=False)
    assert not asset.skins and len(asset.meshes) == 1 and asset.meshes[0].morph_targets
    return asset


def channel_weights(asset: Asset, time: float | None) -> np.ndarray:
    """Every channel's weight at ``time`` s of clip 0 (None: the rest weights)."""
    targets = asset.meshes[0].morph_targets
    weights = np.array(targets.channel_weights, np.float64)
    if time is None:
        return weights
    clip = asset.clips[0]
    for track, channel in enumerate(clip.weight_channel):
        keys = slice(clip.weight_key_offset[track], clip.weight_key_offset[track + 1])
        weights[channel] = np.interp(time * clip.sample_rate, clip.weight_key_frames[keys],
                                     clip.weight_values[keys])
    return weights


def effective(asset: Asset, weights: np.ndarray) -> np.ndarray:
    """Each shape's share: a channel's weight between two neighbouring points of {0, the full
    weights} mixes their shapes linearly; the outer segments go on past the ends."""
    targets = asset.meshes[0].morph_targets
    out = np.zeros(len(targets.shape_weights))
    for channel, (first, count) in enumerate(targets.channel_shapes.tolist()):
        points = sorted([(0.0, None)] + [(float(targets.shape_weights[s]), s)
                                         for s in range(first, first + count)])
        x = float(weights[channel])
        below = [i for i, (p, _) in enumerate(points) if p <= x]
        k = min(max(below[-1] if below else 0, 0), len(points) - 2)
        (a, low), (b, high) = points[k], points[k + 1]
        t = (x - a) / (b - a)
        if low is not None:
            out[low] += 1 - t
        if high is not None:
            out[high] += t
    return out


def reference(asset: Asset, animator: Animator, weights: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
    """The mesh moved by its shapes, then placed by its node's world @ geometry_to_node."""
    mesh = asset.meshes[0]
    targets = mesh.morph_targets
    positions = mesh.positions.astype(np.float64)
    normals = mesh.normals.astype(np.float64)
    for shape, share in enumerate(effective(asset, weights)):
        first, count = targets.shape_ranges[shape]
        moved = targets.vertices[first:first + count].astype(np.intp)
        positions[moved] += share * targets.position_deltas[first:first + count]
        normals[moved] += share * targets.normal_deltas[first:first + count]
    place = animator.world[mesh.node].astype(np.float64) @ mesh.geometry_to_node
    normals = normals @ place[:3, :3].T  # skinning's normal: the matrix, then normalised
    return (positions @ place[:3, :3].T + place[:3, 3],
            normals / np.linalg.norm(normals, axis=1, keepdims=True))


def test_animator_weights_follow_the_clip_and_fade(blend: Asset) -> None:
    animator = Animator.for_asset(blend, 0, time=0.4)
    np.testing.assert_allclose(animator.weights, channel_weights(blend, 0.4), atol=1e-6)
    seen = []
    for _ in range(12):
        animator.advance(0.4)
        np.testing.assert_allclose(animator.weights, channel_weights(blend, animator.time),
                                   atol=1e-6)
        seen.append(animator.weights.copy())
    assert np.ptp(np.array(seen), axis=0).min() > 1.0  # both channels swing
    start = animator.time
    animator.play(None, crossfade=1.0)
    for step in range(1, 4):
        animator.advance(0.25)
        old = channel_weights(blend, (start + 0.25 * step) % animator.clips[0].duration)
        share = 0.25 * step
        np.testing.assert_allclose(animator.weights, old + (channel_weights(blend, None) - old)
                                   * share, atol=1e-6)
    animator.advance(0.5)
    np.testing.assert_allclose(animator.weights, channel_weights(blend, None))
    with pytest.raises(Exception, match="weight track of blend channel 1, but the animator has "
                                        "0 channels"):
        Animator(blend.nodes, blend.clips, 0)


def mixer_errors(ctx, asset: Asset, path: str) -> tuple[float, float, float]:
    """Eight frames of three characters (one replaced, one fading) through the GPU or CPU
    mixer pass: the largest shape movement and position gap (of the mesh's size) and normal
    angle against ``reference``."""
    batch = PoseBatch(compute_world=True)
    stream = GpuSkinning(ctx) if path == "gpu" else CpuSkinning(ctx)
    loaded = LoadedAsset(Path("blend.snw"), asset, [MeshData(m) for m in asset.meshes])

    def character(time: float) -> SkinnedMeshes:
        animator = Animator.for_asset(asset, 0, time=time)
        batch.add(animator)
        return SkinnedMeshes(loaded, animator, [VertexSlot(stream)])

    live = [character(t) for t in (0.0, 1.3, 2.9)]
    size = float(np.ptp(asset.meshes[0].positions, axis=0).max())
    moved = gap = angle = 0.0
    for frame in range(8):
        if frame == 3:
            batch.remove(live.pop(0).animator)
            live.append(character(4.1))
        if frame == 5:
            live[0].animator.play(None, crossfade=0.5)
        batch.advance(0.3)
        stream.layout(batch, live)
        stream.run(batch)
        for instance in live:
            (positions, normals), = stream.read(instance)
            want_p, want_n = reference(asset, instance.animator, instance.animator.weights)
            rest_p, _ = reference(asset, instance.animator, np.zeros(2))
            moved = max(moved, float(np.linalg.norm(want_p - rest_p, axis=1).max()) / size)
            gap = max(gap, float(np.linalg.norm(positions - want_p, axis=1).max()) / size)
            cos = np.clip(np.sum(normals * want_n, axis=1), -1, 1)
            angle = max(angle, float(np.arccos(cos).max()))
    stream.release()
    return moved, gap, angle


@pytest.mark.parametrize("path", ["gpu", "cpu"])
def test_the_mixer_pass_adds_the_blend_shapes(ctx, blend: Asset, path: str) -> None:
    moved, gap, angle = mixer_errors(ctx, blend, path)
    assert moved > 0.1  # the shapes move the mesh by a tenth of its size or more
    assert gap <= 1e-5, gap
    assert angle <= 2e-3, angle  # octahedral snorm16 rest normals on the GPU


@pytest.mark.parametrize("path", ["gpu", "cpu"])
def test_the_mixer_pass_adds_random_normal_deltas(ctx, blend: Asset, path: str) -> None:
    """Every normal delta of the shared files is 0, so a mixer that dropped them passed: the
    same mesh with seeded random normal deltas, which turn the normals by tenths of a radian."""
    import copy

    asset = copy.deepcopy(blend)
    targets = asset.meshes[0].morph_targets
    assert not np.any(blend.meshes[0].morph_targets.normal_deltas)  # why this test exists
    deltas = np.random.default_rng(17).normal(0, 0.4, targets.normal_deltas.shape)
    targets.normal_deltas = deltas.astype(targets.normal_deltas.dtype)
    assert np.all(np.any(targets.normal_deltas != 0, axis=1))  # every delta non-zero
    animator = Animator.for_asset(asset, 0, time=1.3)
    with_deltas = reference(asset, animator, animator.weights)[1]
    without = reference(blend, animator, animator.weights)[1]
    turned = np.arccos(np.clip(np.sum(with_deltas * without, axis=1), -1, 1)).max()
    assert turned > 0.1, turned  # the deltas matter far past the tolerance below
    _, gap, angle = mixer_errors(ctx, asset, path)
    assert gap <= 1e-5, gap
    assert angle <= 2e-3, angle
