"""A small humanoid-like rig with clips keyed at every frame, and plain-numpy reference
sampling of them (float64, written for the tests: no sinewy sampling code)."""

from __future__ import annotations

import numpy as np
from sinewy.core.assets import ROTATION, SCALE, TRANSLATION, Clip, Nodes
from sinewy.core.assets.clipcodec import RAW, TrackData, encode_tracks
from sinewy.core.assets.quantise import FOUR

NAMES = ["root", "hips", "spine", "leg_l", "chest", "shin_l", "neck", "arm_r", "head", "hand_r",
         "foot_l", "fore_r"]
PARENTS = np.array([-1, 0, 1, 1, 2, 3, 4, 4, 6, 7, 5, 9], np.int32)
LEVELS = np.array([[0, 1], [1, 2], [2, 4], [4, 6], [6, 8], [8, 10], [10, 12]], np.int32)
RATE = 30.0


def unit(q: np.ndarray) -> np.ndarray:
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def rig_nodes(seed: int = 1, lengths: np.ndarray | None = None) -> Nodes:
    rng = np.random.default_rng(seed)
    n = len(NAMES)
    translation = rng.normal(size=(n, 3)) * 0.2 + np.array([0, 0.3, 0])
    translation[0] = 0
    if lengths is not None:
        translation *= np.asarray(lengths)[:, None]
    rotation = unit(np.array([0, 0, 0, 1.0]) + rng.normal(size=(n, 4)) * 0.2)
    return Nodes(list(NAMES), PARENTS.copy(), LEVELS.copy(), translation.astype(np.float32),
                 rotation.astype(np.float32), np.ones((n, 3), np.float32), np.ones(n, bool))


def make_clip(name: str, frames: int, seed: int, *, travel: float = 0.0,
              turn: float = 0.0, nodes: tuple[int, ...] = tuple(range(1, 12)),
              scale: bool = False) -> tuple[Clip, dict]:
    """A clip with keys at every frame on ``nodes`` (random smooth rotations; the hips also
    translate ``travel`` m along z and turn ``turn`` rad about y over the clip). Returns the clip
    and its keys ``{(node, channel): values (frames, width)}`` for the reference."""
    rng = np.random.default_rng(seed)
    phase = np.linspace(0, 2 * np.pi, frames)
    keys: dict[tuple[int, int], np.ndarray] = {}
    for node in nodes:
        axis = unit(rng.normal(size=3))
        angle = 0.6 * np.sin(phase + rng.uniform(0, 6))[:, None]
        q = np.concatenate([axis * np.sin(angle / 2), np.cos(angle / 2)], axis=1)
        if node == 1 and turn:
            yaw = np.linspace(0, turn, frames)[:, None]
            q = np.concatenate([np.zeros((frames, 1)), np.sin(yaw / 2), np.zeros((frames, 1)),
                                np.cos(yaw / 2)], axis=1)
        keys[(node, ROTATION)] = unit(q)
        if node == 1:
            t = np.stack([0.05 * np.sin(phase), 0.9 + 0.03 * np.cos(2 * phase),
                          np.linspace(0, travel, frames)], axis=1)
            keys[(node, TRANSLATION)] = t
        if scale and node == 2:
            keys[(node, SCALE)] = 1 + 0.1 * np.sin(phase)[:, None] * np.ones((1, 3))
    tracks = [TrackData(node, ch, FOUR if ch == ROTATION else 0, RAW, 0,
                        np.arange(frames), values.astype(np.float32))
              for (node, ch), values in sorted(keys.items())]
    records, widths, bits = encode_tracks(tracks, frames)
    clip = Clip(name, duration=(frames - 1) / RATE, sample_rate=RATE, source_fps=RATE,
                start_time=0.0, frames=frames, tracks=records, widths=widths, bits=bits)
    return clip, keys


def slerp64(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    d = np.sum(a * b, axis=-1, keepdims=True)
    b = np.where(d < 0, -b, b)
    d = np.abs(d).clip(max=1.0)
    theta = np.arccos(d)
    small = theta < 1e-6
    s = np.where(small, 1.0, np.sin(theta))
    wa = np.where(small, 1 - t, np.sin((1 - t) * theta) / s)
    wb = np.where(small, t, np.sin(t * theta) / s)
    return wa * a + wb * b


def reference_pose(nodes: Nodes, keys: dict, frames: int, time: float):
    """Local TRS (float64) of a keyed clip at ``time`` s (holding at the ends)."""
    f = np.clip(time * RATE, 0, frames - 1)
    i = min(int(np.floor(f)), frames - 2)
    u = f - i
    t = nodes.translation.astype(np.float64).copy()
    r = nodes.rotation.astype(np.float64).copy()
    s = nodes.scale.astype(np.float64).copy()
    for (node, channel), values in keys.items():
        a, b = values[i].astype(np.float64), values[i + 1].astype(np.float64)
        if channel == ROTATION:
            r[node] = slerp64(a, b, u)
        elif channel == TRANSLATION:
            t[node] = a + (b - a) * u
        elif channel == SCALE:
            s[node] = a + (b - a) * u
    return t, r, s


def qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz],
                    axis=-1)


def qmat(q: np.ndarray) -> np.ndarray:
    x, y, z, w = np.moveaxis(unit(q), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)


def world(parents: np.ndarray, t: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """World matrices (float64) of a local TRS pose, node by node."""
    out = np.zeros((len(parents), 4, 4))
    for i, p in enumerate(parents):
        m = np.eye(4)
        m[:3, :3] = qmat(r[i]) * s[i][None, :]
        m[:3, 3] = t[i]
        out[i] = m if p < 0 else out[p] @ m
    return out


def same_rotation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The angle (rad) between rotations (either sign of quaternion)."""
    d = qmul(unit(np.asarray(a, float)) * np.array([-1, -1, -1, 1]), unit(np.asarray(b, float)))
    return 2 * np.arctan2(np.linalg.norm(d[..., :3], axis=-1), np.abs(d[..., 3]))
