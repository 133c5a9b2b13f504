"""IK after sampling and before skinning: two-bone IK and aim (look-at) along a chain, each one
batched pass over every character (a Python loop over a chain's few joints, never characters).

Targets, poles and up vectors are in the character's model space. Two-bone IK turns the upper
and middle joints of a chain ``upper -> middle -> end`` (each the parent of the next) so that
the end reaches the target (bone lengths kept: only rotations change), bending in the plane of
the pole; an unreachable target is pointed at, and ``soft`` (m) eases the last stretch to full
extension as ozz-animation's soften. Aim turns the joints of a chain, each a share of what
remains, so that ``axis`` of the last joint points at the target within ``limit`` rad of where
it pointed, then rolls it about that axis towards ``up``. ``weight`` (0..1 per character)
blends each result with the pose it started from.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from sinewy.core.math import quat_conj, quat_mul, quat_normalize, quat_rotate, slerp

from .player import member_rows, read_rows, write_rows

if TYPE_CHECKING:
    from .animator import Animator
    from .batch import PoseBatch

_EPS = 1e-9


def from_to(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The shortest rotations taking directions ``u`` to ``v`` ``(M, 3)`` (float64 quats)."""
    u = u / np.maximum(np.linalg.norm(u, axis=-1, keepdims=True), _EPS)
    v = v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), _EPS)
    w = 1.0 + np.sum(u * v, axis=-1, keepdims=True)
    axis = np.cross(u, v)
    opposite = w[:, 0] < 1e-9  # any axis perpendicular to u
    if opposite.any():
        side = np.where(np.abs(u[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
        axis[opposite] = np.cross(u, side)[opposite]
        w[opposite] = 0.0
    return quat_normalize(np.concatenate([axis, w], axis=-1))


def partial(q: np.ndarray, fraction: np.ndarray | float) -> np.ndarray:
    """``fraction`` of each rotation ``q`` ``(M, 4)`` (``slerp(identity, q, fraction)``, along
    the shorter arc), float64."""
    q = np.where(q[:, 3:] < 0, -q, q).astype(np.float64)
    sine = np.linalg.norm(q[:, :3], axis=1)
    half = np.arctan2(sine, q[:, 3]) * fraction
    axis = q[:, :3] / np.maximum(sine, _EPS)[:, None]
    return np.concatenate([axis * np.sin(half)[:, None], np.cos(half)[:, None]], axis=1)


def blend_back(original: np.ndarray, done: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """``done`` rotations ``(M, K, 4)`` blended back towards ``original`` by ``1 - weight``."""
    w = np.clip(np.asarray(weight, np.float32), 0, 1)
    if (w == 1).all():
        return done
    return slerp(original, done, np.repeat(w[:, None], done.shape[1], axis=1))


def ancestors(parents: np.ndarray, node: int) -> list[int]:
    """``node``'s ancestors from the root down, without ``node``."""
    path = []
    p = int(parents[node])
    while p >= 0:
        path.append(p)
        p = int(parents[p])
    return path[::-1]


def model_frames(translation: np.ndarray, rotation: np.ndarray, scale: np.ndarray,
                 parents: np.ndarray, nodes: Sequence[int],
                 base: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Model-space positions ``(M, K + 1, 3)``, rotations ``(M, K + 1, 4)`` and scales of the
    parent of ``nodes[0]`` then of each of ``nodes`` (a parent chain), float64, from local TRS
    ``(M, N, .)`` (scales compose per axis: exact for uniform scale). ``base`` is the parent's
    frame when already known (``parent_frame``)."""
    position, quat, size = parent_frame(translation, rotation, scale, parents, nodes[0]) \
        if base is None else base
    positions, quats, sizes = [position], [quat], [size]
    for node in nodes:
        position = position + quat_rotate(quat, size * translation[:, node])
        quat = quat_mul(quat, rotation[:, node].astype(np.float64))
        size = size * scale[:, node]
        positions.append(position)
        quats.append(quat)
        sizes.append(size)
    return np.stack(positions, 1), np.stack(quats, 1), np.stack(sizes, 1)


def parent_frame(translation: np.ndarray, rotation: np.ndarray, scale: np.ndarray,
                 parents: np.ndarray, node: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The model-space position, rotation and scale of ``node``'s parent (float64)."""
    m = len(translation)
    position, quat, size = np.zeros((m, 3)), np.tile([0, 0, 0, 1.0], (m, 1)), np.ones((m, 3))
    for p in ancestors(parents, node):
        position = position + quat_rotate(quat, size * translation[:, p])
        quat = quat_mul(quat, rotation[:, p].astype(np.float64))
        size = size * scale[:, p]
    return position, quat, size


def turn_local(rotation: np.ndarray, parent: np.ndarray, turn: np.ndarray) -> np.ndarray:
    """A joint's local rotation after turning it by ``turn`` in model space (``parent``: its
    parent's model rotation)."""
    return quat_normalize(quat_mul(quat_mul(quat_conj(parent), turn),
                                   quat_mul(parent, rotation)))


def two_bone(translation: np.ndarray, rotation: np.ndarray, scale: np.ndarray,
             parents: np.ndarray, chain: Sequence[int], target: np.ndarray, pole: np.ndarray,
             weight: np.ndarray, soft: float = 0.0) -> None:
    """Two-bone IK on ``chain`` (upper, middle, end) of ``M`` characters' poses (in place on
    ``rotation``)."""
    a, b, _ = chain
    positions, quats, _ = model_frames(translation, rotation, scale, parents, chain)
    pa, pb, pc = (positions[:, i] for i in (1, 2, 3))
    l1 = np.linalg.norm(pb - pa, axis=1)
    l2 = np.linalg.norm(pc - pb, axis=1)
    to = np.asarray(target, np.float64) - pa
    d = np.linalg.norm(to, axis=1)
    direction = to / np.maximum(d, _EPS)[:, None]
    reach = l1 + l2
    if soft > 0:
        start = reach - soft
        eased = start + soft * (1 - np.exp(-(d - start) / soft))
        d = np.where(d > start, eased, d)
    d = np.clip(d, np.abs(l1 - l2) + 1e-7, reach)
    bend = np.asarray(pole, np.float64) - pa
    bend -= np.sum(bend * direction, axis=1, keepdims=True) * direction
    current = (pb - pa) - np.sum((pb - pa) * direction, axis=1, keepdims=True) * direction
    bend = np.where(np.linalg.norm(bend, axis=1, keepdims=True) > 1e-6, bend, current)
    bend /= np.maximum(np.linalg.norm(bend, axis=1, keepdims=True), _EPS)
    cos_a = np.clip((l1 ** 2 + d ** 2 - l2 ** 2) / np.maximum(2 * l1 * d, _EPS), -1, 1)
    mid = pa + l1[:, None] * (cos_a[:, None] * direction + np.sqrt(1 - cos_a ** 2)[:, None] * bend)
    end = pa + d[:, None] * direction
    turn_a = from_to(pb - pa, mid - pa)
    moved_end = quat_rotate(turn_a, pc - pa) + pa
    turn_b = from_to(moved_end - mid, end - mid)
    original = rotation[:, [a, b]].copy()
    new_a = turn_local(rotation[:, a].astype(np.float64), quats[:, 0], turn_a)
    b_parent = quat_mul(turn_a, quats[:, 1])  # the upper joint's model rotation once turned
    new_b = turn_local(rotation[:, b].astype(np.float64), b_parent, turn_b)
    done = np.stack([new_a, new_b], 1).astype(np.float32)
    rotation[:, [a, b]] = blend_back(original, done, weight)


def aim(translation: np.ndarray, rotation: np.ndarray, scale: np.ndarray,
        parents: np.ndarray, chain: Sequence[int], shares: Sequence[float], target: np.ndarray,
        axis: np.ndarray, up: np.ndarray | None, limit: float, weight: np.ndarray) -> None:
    """Aim ``axis`` (local to the chain's last joint) at ``target``, turning the joints of
    ``chain`` (a parent chain) by ``shares`` of the turn (in place on ``rotation``)."""
    original = rotation[:, list(chain)].copy()
    axis = np.asarray(axis, np.float64)
    shares = np.asarray(shares, np.float64)
    remaining = shares[::-1].cumsum()[::-1]
    first = None
    base = parent_frame(translation, rotation, scale, parents, chain[0])
    for i, node in enumerate(chain):
        positions, quats, _ = model_frames(translation, rotation, scale, parents, chain, base)
        eye = positions[:, -1]
        pointing = quat_rotate(quats[:, -1], np.broadcast_to(axis, eye.shape))
        first = pointing if first is None else first
        # where to point: towards the target from here, within ``limit`` of where it pointed
        goal = np.asarray(target, np.float64) - eye
        if limit < np.pi:
            full = from_to(first, goal)
            angle = 2 * np.arctan2(np.linalg.norm(full[:, :3], axis=1), np.abs(full[:, 3]))
            part = np.where(angle > limit, limit / np.maximum(angle, _EPS), 1.0)
            goal = quat_rotate(partial(full, part), first)
        fraction = shares[i] / remaining[i] if remaining[i] > 0 else 0.0
        turn = from_to(pointing, goal)
        turn = turn if fraction == 1 else partial(turn, fraction)
        rotation[:, node] = turn_local(rotation[:, node].astype(np.float64), quats[:, i],
                                       turn).astype(np.float32)
    if up is not None:  # roll the last joint about the aim axis towards ``up``
        _, quats, _ = model_frames(translation, rotation, scale, parents, chain, base)
        last = quats[:, -1]
        pointing = quat_rotate(last, np.broadcast_to(axis, (len(last), 3)))
        side = np.cross(axis, [0.0, 1.0, 0.0]) if abs(axis[1]) < 0.9 else np.cross(axis,
                                                                                  [1.0, 0, 0])
        local_up = np.cross(side, axis)
        have = quat_rotate(last, np.broadcast_to(local_up, pointing.shape))
        want = np.broadcast_to(np.asarray(up, np.float64), pointing.shape)
        flat = [v - np.sum(v * pointing, 1, keepdims=True) * pointing for v in (have, want)]
        roll = from_to(*flat)
        rotation[:, chain[-1]] = turn_local(rotation[:, chain[-1]].astype(np.float64),
                                            quats[:, -2], roll).astype(np.float32)
    rotation[:, list(chain)] = blend_back(original, rotation[:, list(chain)], weight)


class _Pass:
    """An IK pass as a PoseBatch driver over ``animators`` (instances of one skeleton)."""

    def __init__(self, animators: Sequence[Animator], names: Sequence[str],
                 batch: PoseBatch | None) -> None:
        self.animators = list(animators)
        skeleton = self.animators[0].skeleton
        self.parents = skeleton.parents
        known = list(skeleton.nodes.names)
        missing = [n for n in names if n not in known]
        if missing:
            raise KeyError(f"{type(self).__name__}: no node {missing[0]!r} in the skeleton")
        self.chain = [known.index(n) for n in names]
        for parent, child in zip(self.chain, self.chain[1:], strict=False):
            if self.parents[child] != parent:
                raise ValueError(f"{type(self).__name__}: {known[child]!r} is not a child of "
                                 f"{known[parent]!r}: expected a parent chain")
        m = len(self.animators)
        self.target = np.zeros((m, 3))
        self.weight = np.ones(m)
        self.batch = batch if batch is not None else self.animators[0].batch
        for animator in self.animators:
            self.batch.add(animator)
        self._present, self._rows, self._layout = None, None, -1
        self.batch.drivers.append(self)

    def step(self, dt: float) -> None:
        """IK has no clock."""

    def replace(self, old: Animator, new: Animator) -> bool:
        """Solve on ``new`` in place of ``old`` (its character reloaded from its file); False,
        letting go of the character, when the new skeleton's chain is not the same."""
        index = next((i for i, animator in enumerate(self.animators) if animator is old), None)
        if index is None or list(new.skeleton.parents) != list(self.parents) or list(
                old.skeleton.nodes.names) != list(new.skeleton.nodes.names):
            return False
        self.animators[index] = new
        self.batch.add(new)
        self._layout = -1
        return True

    def write(self, batch: PoseBatch) -> None:
        """Solve on the members' rows of ``batch`` (after sampling and graphs); a character
        whose animator left the batch (despawned) is skipped."""
        if self._layout != batch.layout_version:
            self._present, self._rows = member_rows(batch, self.animators, len(self.parents))
            self._layout = batch.layout_version
        rows, count = self._rows, len(self._present)
        t, r, s = (read_rows(a, rows, count) for a in (batch.translation, batch.rotation,
                                                        batch.scale))
        self.solve(t, r, s, self._present)
        write_rows(batch.rotation, rows, r)


class TwoBoneIK(_Pass):
    """Two-bone IK on the chain ``upper, middle, end`` (node names) of ``animators``: set
    ``target`` and ``pole`` (model space, ``(M, 3)``) and ``weight`` ``(M,)`` each frame."""

    def __init__(self, animators: Sequence[Animator], upper: str, middle: str, end: str, *,
                 soft: float = 0.0, batch: PoseBatch | None = None) -> None:
        super().__init__(animators, (upper, middle, end), batch)
        self.pole = np.zeros((len(self.animators), 3))
        self.pole[:, 2] = 1.0
        self.soft = float(soft)

    def solve(self, t: np.ndarray, r: np.ndarray, s: np.ndarray, who: np.ndarray) -> None:
        two_bone(t, r, s, self.parents, self.chain, self.target[who], self.pole[who],
                 self.weight[who], self.soft)


class AimIK(_Pass):
    """Aim (look-at) along ``chain`` (node names, parent first, e.g. neck then head): the last
    joint's ``axis`` points at ``target`` (model space ``(M, 3)``), each joint taking its
    ``shares`` of the turn (equal by default), within ``limit`` rad, rolled towards ``up``."""

    def __init__(self, animators: Sequence[Animator], chain: Sequence[str], *,
                 axis: Sequence[float] = (0, 0, 1), up: Sequence[float] | None = (0, 1, 0),
                 shares: Sequence[float] | None = None, limit: float = np.pi,
                 batch: PoseBatch | None = None) -> None:
        super().__init__(animators, chain, batch)
        self.axis = np.asarray(axis, np.float64) / np.linalg.norm(axis)
        self.up = None if up is None else np.asarray(up, np.float64)
        self.shares = np.ones(len(self.chain)) if shares is None else np.asarray(shares, float)
        self.limit = float(limit)

    def solve(self, t: np.ndarray, r: np.ndarray, s: np.ndarray, who: np.ndarray) -> None:
        aim(t, r, s, self.parents, self.chain, self.shares, self.target[who], self.axis,
            self.up, self.limit, self.weight[who])
