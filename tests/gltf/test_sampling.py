"""Animation sampling against a plain reading of the spec written here (scalar Python, no
code of the converter): a node animated by CUBICSPLINE translation and rotation and STEP scale,
and STEP morph weights, converted losslessly, loaded and played through the runtime
(``pose_asset``, on the CPU and, at the grid, the GPU path), matches the spec's Hermite spline
and step rule at the clip's sample grid and, for the spline, between grid frames too."""

from __future__ import annotations

import math

import numpy as np
import pytest
from gltf_build import Builder
from sinewy.anim.cli import pose_asset
from sinewy.core.assets import load_asset
from sinewy.gltf import convert_file

TIMES = [0.0, 0.5, 1.25, 2.0]
QUAD = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float64)
DELTA = np.array([[0, 0, 0.5], [0, 0, 0], [0, 0, 0], [0, 0, -0.25]], np.float64)


def _keys(rng: np.random.Generator, width: int, rotation: bool = False) -> np.ndarray:
    """CUBICSPLINE output: per key, in-tangent, value, out-tangent."""
    out = rng.normal(size=(len(TIMES), 3, width)) * 0.5
    if rotation:
        out[:, 1] /= np.linalg.norm(out[:, 1], axis=1, keepdims=True)
    return out


def spec_cubic(times: list[float], keys: np.ndarray, t: float) -> np.ndarray:
    """The spec's CUBICSPLINE at ``t`` (held before the first key and after the last)."""
    if t <= times[0]:
        return keys[0, 1]
    if t >= times[-1]:
        return keys[-1, 1]
    k = max(i for i in range(len(times)) if times[i] <= t)
    td = times[k + 1] - times[k]
    s = (t - times[k]) / td
    return ((2 * s**3 - 3 * s**2 + 1) * keys[k, 1] + td * (s**3 - 2 * s**2 + s) * keys[k, 2]
            + (-2 * s**3 + 3 * s**2) * keys[k + 1, 1] + td * (s**3 - s**2) * keys[k + 1, 0])


def spec_step(times: list[float], values: np.ndarray, t: float) -> np.ndarray:
    """The spec's STEP: the value of the last key at or before ``t``."""
    return values[max([i for i in range(len(times)) if times[i] <= t], default=0)]


def _rotation_matrix(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


@pytest.fixture(scope="module")
def animated(tmp_path_factory: pytest.TempPathFactory) -> tuple:
    rng = np.random.default_rng(7)
    translation, rotation = _keys(rng, 3), _keys(rng, 4, rotation=True)
    scale = rng.uniform(0.5, 2.0, size=(len(TIMES), 3))
    weights = np.array([0.0, 1.0, 0.25, 0.75])
    b = Builder()
    positions = b.accessor(QUAD.astype(np.float32), minmax=True)
    normals = b.accessor(np.tile([0, 0, 1], (4, 1)).astype(np.float32))
    target = b.accessor(DELTA.astype(np.float32))
    indices = b.accessor(np.array([0, 1, 2, 0, 2, 3], np.uint16))
    mesh = b.add("meshes", {"primitives": [{"attributes": {"POSITION": positions,
                                                           "NORMAL": normals},
                                            "indices": indices,
                                            "targets": [{"POSITION": target}]}],
                            "weights": [0.0]})
    child = b.add("nodes", {"name": "quad", "mesh": mesh})
    root = b.add("nodes", {"name": "root", "children": [child], "translation": [0, 1, 0]})
    b.json["scenes"], b.json["scene"] = [{"nodes": [root]}], 0
    times = b.accessor(np.array(TIMES, np.float32), minmax=True)
    samplers = [
        {"input": times, "output": b.accessor(translation.reshape(-1, 3).astype(np.float32)),
         "interpolation": "CUBICSPLINE"},
        {"input": times, "output": b.accessor(rotation.reshape(-1, 4).astype(np.float32)),
         "interpolation": "CUBICSPLINE"},
        {"input": times, "output": b.accessor(scale.astype(np.float32)),
         "interpolation": "STEP"},
        {"input": times, "output": b.accessor(weights.astype(np.float32)),
         "interpolation": "STEP"}]
    channels = [{"sampler": i, "target": {"node": child, "path": path}}
                for i, path in enumerate(["translation", "rotation", "scale", "weights"])]
    b.add("animations", {"name": "curves", "samplers": samplers, "channels": channels})
    folder = tmp_path_factory.mktemp("sampling")
    out = folder / "curves.snw"
    convert_file(b.glb(folder / "curves.glb"), out, max_error_mm=0.0, quantise=False)
    return load_asset(out), translation, rotation.astype(np.float32), scale, weights


def _expected(animated: tuple, t: float) -> np.ndarray:
    _, translation, rotation, scale, weights = animated
    q = spec_cubic(TIMES, rotation.astype(np.float64), t)
    local = QUAD + spec_step(TIMES, weights, t) * DELTA
    world = (local * spec_step(TIMES, scale, t)) @ _rotation_matrix(q).T
    return world + spec_cubic(TIMES, translation, t) + [0, 1, 0]


@pytest.mark.parametrize("path", ["cpu", "gpu"])
def test_grid_frames_match_the_spec(animated: tuple, path: str) -> None:
    asset = animated[0]
    clip = asset.clips[0]
    assert clip.sample_rate >= 120  # curves get a fine grid
    for frame in range(0, round(2.0 * clip.sample_rate) + 1, 7 if path == "cpu" else 37):
        t = frame / clip.sample_rate
        ours = pose_asset(asset, clip, t, gpu=path == "gpu")[0].astype(np.float64)
        np.testing.assert_allclose(ours, _expected(animated, t), atol=2e-5, err_msg=f"t={t}")


def test_spline_between_grid_frames(animated: tuple) -> None:
    asset = animated[0]
    clip = asset.clips[0]
    steps = {TIMES[1], TIMES[2], TIMES[3]}
    for t in np.random.default_rng(3).uniform(0, 2.2, 40):
        if any(abs(t - key) < 1.0 / clip.sample_rate for key in steps):
            continue  # the step rule holds to within one grid frame of a STEP key
        ours = pose_asset(asset, clip, float(t))[0].astype(np.float64)
        np.testing.assert_allclose(ours, _expected(animated, float(t)), atol=2e-3,
                                   err_msg=f"t={t}")


def test_grid_rates() -> None:
    from sinewy.gltf.animation import grid_rate

    assert grid_rate([np.arange(10) / 30], False, 0.3) == 30
    assert grid_rate([np.arange(10) / 24, np.arange(10) / 60], False, 0.4) == 120
    assert grid_rate([np.array([0.0, 0.0123, 0.5])], False, 0.5) == 240
    assert grid_rate([np.arange(10) / 30], True, 0.3) == 120  # curves: at least 120 Hz
    assert grid_rate([np.array([0.0, 0.0123, 1000.0])], False, 1000.0) == 60  # <= 65536 frames


def test_spec_reader_is_not_trivial() -> None:
    # The hand-written reader itself: at a key, the key's value; halfway, not the average.
    keys = np.array([[[0.0], [0.0], [2.0]], [[4.0], [1.0], [0.0]]])
    assert spec_cubic([0.0, 1.0], keys, 1.0)[0] == 1.0
    assert not math.isclose(spec_cubic([0.0, 1.0], keys, 0.5)[0], 0.5)
    assert spec_step([0.0, 1.0], np.array([3.0, 5.0]), 0.99) == 3.0
