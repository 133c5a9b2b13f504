"""Plain per-track, per-node reference playback for the animation tests: what the runtime's
vectorised sampling, batched pass and world matrices must agree with (simple loops, float64)."""

from __future__ import annotations

import numpy as np
from sinewy.anim.sampling import Pose
from sinewy.core.assets import ROTATION, Asset, Clip


def slerp_reference(q0: np.ndarray, q1: np.ndarray, t: float) -> np.ndarray:
    q0, q1 = q0.astype(np.float64), q1.astype(np.float64)
    if np.dot(q0, q1) < 0:
        q1 = -q1
    angle = np.arccos(min(1.0, abs(np.dot(q0, q1))))
    if angle < 1e-6:
        q = (1 - t) * q0 + t * q1
    else:
        q = (np.sin((1 - t) * angle) * q0 + np.sin(t * angle) * q1) / np.sin(angle)
    return q / np.linalg.norm(q)


def track_reference(frames: np.ndarray, values: np.ndarray, at: float, rotation: bool):
    if at <= frames[0] or len(frames) == 1:
        return values[0]
    if at >= frames[-1]:
        return values[-1]
    k = int(np.searchsorted(frames, at, side="right")) - 1
    t = (at - frames[k]) / (frames[k + 1] - frames[k])
    if rotation:
        return slerp_reference(values[k], values[k + 1], t)
    return values[k] + (values[k + 1] - values[k]) * t


def pose_reference(asset: Asset, clip: int | Clip | None, time: float) -> Pose:
    """The pose of ``clip`` (an index or a clip; None: rest) at ``time`` s, track by track."""
    pose = Pose.rest(asset.nodes)
    if clip is None:
        return pose
    if isinstance(clip, int):
        clip = asset.clips[clip]
    for k in range(clip.track_count):
        frames, values = clip.decode_track(k)
        value = track_reference(frames, values, time * clip.sample_rate,
                                clip.track_channel[k] == ROTATION)
        pose.channel(int(clip.track_channel[k]))[clip.track_node[k]] = value
    return pose


def same_rotations(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(np.sum(a * b, axis=-1))


def world_reference(asset: Asset, pose: Pose) -> np.ndarray:
    n = len(asset.nodes)
    world = np.zeros((n, 4, 4))
    for i in range(n):
        x, y, z, w = pose.rotation[i].astype(np.float64)
        r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        local = np.eye(4)
        local[:3, :3] = r * pose.scale[i]
        local[:3, 3] = pose.translation[i]
        p = asset.nodes.parents[i]
        world[i] = local if p < 0 else world[p] @ local
    return world


def blend_reference(a: Pose, b: Pose, weight: float) -> Pose:
    """``a`` towards ``b`` by ``weight``, node by node (lerp, slerp)."""
    out = Pose(a.translation.copy(), a.rotation.copy(), a.scale.copy())
    out.translation[:] = a.translation + (b.translation - a.translation) * weight
    out.scale[:] = a.scale + (b.scale - a.scale) * weight
    for i in range(len(a.rotation)):
        out.rotation[i] = slerp_reference(a.rotation[i], b.rotation[i], weight)
    return out
