"""Root motion: a root (or hips) node's travel taken out of a clip and given as a delta.

The root's model-space position (through its parents' rest pose) and its yaw (the twist of its
model-space rotation about y) are tabled once per clip at each sample frame (yaw unwrapped, so a
clip may turn any amount). The pose keeps the first frame's values on the extracted axes and
yaw; the motion between two clip times is the planar rigid motion ``(dx, dy, dz, dyaw)``, in the
character's frame at the start time, that carries the root's place and heading at the start to
those at the end (turning about the root's first-frame place). Steps across loop ends compose
the tail of the loop, the whole loop as often as it is passed (by repeated squaring) and the
head of the next, so loops wrap exactly; a backward step is the inverse of the forward motion.
"""

from __future__ import annotations

import numpy as np
from sinewy.core.math import mat_to_quat, quat_mul, trs_compose, world_matrices
from sinewy.core.tracks import DecodedClip, sample_track

from .blend import Poses


def yaw_quat(angle: np.ndarray) -> np.ndarray:
    """Rotations by ``angle`` rad about y (float32 ``(..., 4)`` xyzw)."""
    half = np.asarray(angle, np.float64) * 0.5
    q = np.zeros((*half.shape, 4), np.float32)
    q[..., 1], q[..., 3] = np.sin(half), np.cos(half)
    return q


def rotate_y(v: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Vectors ``(M, 3)`` rotated by ``angle`` ``(M,)`` about y."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * v[:, 0] + s * v[:, 2], v[:, 1], c * v[:, 2] - s * v[:, 0]], axis=1)


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Motion ``a`` then ``b`` (``(M, 4)``: b is in the frame that ``a`` ends in)."""
    return np.concatenate([a[:, :3] + rotate_y(b[:, :3], a[:, 3]), (a[:, 3] + b[:, 3])[:, None]],
                          axis=1)


def invert(m: np.ndarray) -> np.ndarray:
    """The motion undoing ``m``."""
    return np.concatenate([-rotate_y(m[:, :3], -m[:, 3]), -m[:, 3:]], axis=1)


def power(m: np.ndarray, n: np.ndarray) -> np.ndarray:
    """``m`` repeated ``n`` times (``n`` int ``(M,)`` >= 0), by repeated squaring."""
    result = np.zeros_like(m)
    n = n.astype(np.int64).copy()
    while n.any():
        odd = (n & 1).astype(bool)
        result = np.where(odd[:, None], compose(result, m), result)
        m = compose(m, m)
        n >>= 1
    return result


class RootTable:
    """One clip's root motion on node ``node`` of a skeleton (rest pose arrays and parents)."""

    def __init__(self, clip: DecodedClip, node: int, rest: Poses, parents: np.ndarray,
                 levels: list[tuple[int, int]], axes: str, yaw: bool) -> None:
        self.duration = clip.duration
        self.rate = clip.sample_rate
        self.node = node
        self.mask = np.array([a in axes for a in "xyz"], np.float64)
        self.yaw = yaw
        local = trs_compose(*(a[0] for a in rest.arrays))
        parent = int(parents[node])
        world = world_matrices(local, parents, levels)
        self.parent = (world[parent] if parent >= 0 else np.eye(4)).astype(np.float64)
        linear = self.parent[:3, :3]
        self.inverse_linear = np.linalg.inv(linear)
        unit = linear / np.cbrt(np.linalg.det(linear))
        self.parent_rotation = mat_to_quat(unit.astype(np.float32))
        self.parent_inverse = self.parent_rotation * np.float32([-1, -1, -1, 1])
        frames = np.arange(int(np.ceil(self.duration * self.rate - 1e-9)) + 1, dtype=np.float64)
        frames = np.minimum(frames, self.duration * self.rate)
        self.times = frames / self.rate
        t = self._track(clip.translation, rest.translation[0, node], frames, False)
        q = self._track(clip.rotation, rest.rotation[0, node], frames, True)
        self.positions = t @ linear.T + self.parent[:3, 3]
        model = quat_mul(self.parent_rotation, q.astype(np.float32)).astype(np.float64)
        self.yaws = np.unwrap(2 * np.arctan2(model[:, 1], model[:, 3])) if yaw else \
            np.zeros(len(frames))
        self.loop_motion = self.segment(np.zeros(1), np.full(1, self.duration))

    def _track(self, keys, rest: np.ndarray, frames: np.ndarray, rotation: bool) -> np.ndarray:
        found = np.flatnonzero(keys.nodes == self.node)
        if not len(found):
            return np.repeat(rest[None].astype(np.float64), len(frames), axis=0)
        k = int(found[0])
        rows = slice(int(keys.start[k]), int(keys.end[k]))
        return sample_track(keys.frames[rows], keys.values[rows], frames,
                            rotation=rotation).astype(np.float64)

    def position(self, time: np.ndarray) -> np.ndarray:
        return np.stack([np.interp(time, self.times, self.positions[:, a]) for a in range(3)], 1)

    def yaw_at(self, time: np.ndarray) -> np.ndarray:
        return np.interp(time, self.times, self.yaws)

    def segment(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The motion from clip time ``a`` to ``b`` (both within one loop)."""
        moved = (self.position(b) - self.position(a)) * self.mask
        turned = self.yaw_at(a) - self.yaws[0]
        spin = self.yaw_at(b) - self.yaw_at(a)
        moved = rotate_y(moved, -turned)
        if self.yaw:  # the character turns about the root's first-frame place, not its origin
            pivot = np.repeat(self.positions[:1] * [1.0, 0.0, 1.0], len(a), axis=0)
            moved += pivot - rotate_y(pivot, spin)
        return np.concatenate([moved, spin[:, None]], axis=1)

    def motion(self, t0: np.ndarray, step: np.ndarray, loop: bool) -> np.ndarray:
        """The motion ``(M, 4)`` of a step of ``step`` s from clip time ``t0``."""
        d = self.duration
        if not loop or d <= 0:
            t1 = np.clip(t0 + step, 0.0, d)
            return np.where((step >= 0)[:, None], self.segment(t0, t1),
                            invert(self.segment(t1, t0)))
        a = np.where(step >= 0, t0, t0 + step)
        b = np.where(step >= 0, t0 + step, t0)
        ka, kb = np.floor(a / d), np.floor(b / d)
        ra, rb = a - ka * d, b - kb * d
        within = self.segment(ra, np.where(ka == kb, rb, d))
        whole = power(np.repeat(self.loop_motion, len(a), axis=0), np.maximum(kb - ka - 1, 0))
        across = compose(compose(within, whole), self.segment(np.zeros_like(rb), rb))
        forward = np.where((ka == kb)[:, None], within, across)
        return np.where((step >= 0)[:, None], forward, invert(forward))

    def extract(self, poses: Poses, times: np.ndarray) -> None:
        """Take the motion out of the root's sampled pose (in place): the first frame's
        position on the extracted axes, and its yaw."""
        node = self.node
        t = poses.translation[:, node].astype(np.float64)
        p = t @ self.parent[:3, :3].T + self.parent[:3, 3]
        p0 = self.positions[0]
        turn = self.yaws[0] - self.yaw_at(times)
        p = p0 + rotate_y(p - p0, turn)
        p = p * (1 - self.mask) + p0 * self.mask
        poses.translation[:, node] = (p - self.parent[:3, 3]) @ self.inverse_linear.T
        if self.yaw:
            spin = quat_mul(self.parent_inverse, quat_mul(yaw_quat(turn), self.parent_rotation))
            poses.rotation[:, node] = quat_mul(spin, poses.rotation[:, node])
