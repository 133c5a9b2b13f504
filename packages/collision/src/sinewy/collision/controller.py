"""A kinematic capsule character controller: many characters moved against a ``TriangleMesh``
in one vectorised pass per sweep. A move walks the mesh's tree once, gathering each
character's nearby triangles (``collision.nearby``); its sweeps test only those.

Each ``move`` is swept, not sampled (capsule casts), so no speed tunnels through a wall:
1. push out of any overlap (along the contacts' normals);
2. slide the horizontal part of the motion: sweep, stop at the hit (``skin`` off the surface),
   keep what remains along the surface, up to ``iterations`` sweeps; a floor no steeper than
   ``max_slope`` is walked along, anything steeper blocks like a vertical wall;
3. a grounded character that was blocked also tries the same slide lifted by
   ``step_height`` and set down again, and takes it when it gets farther and lands on
   walkable floor (a step up);
4. the vertical part (the game's gravity or jump) is swept, sliding down steeper slopes;
5. a character that was grounded and is not moving up snaps down to the floor within
   ``snap`` (walking down ramps and steps), and ``grounded``, ``floor_normal`` and
   ``floor_triangle`` say what it stands on: the walkable surface the downward sweep meets,
   or, where it meets an edge, the most upright walkable face the bottom sphere touches.
Up is +Y. The position is the bottom of the capsule (its feet).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from sinewy.collision.mesh import MeshError, TriangleMesh, _points
from sinewy.collision.nearby import Nearby

UP = np.array([0.0, 1.0, 0.0])
NONE = -1


class CharacterControllers:
    """``N`` capsule characters of one size (``radius``, total ``height``) at ``positions``
    ``(N, 3)`` (feet). ``step_height``: the tallest step walked up; ``max_slope``: the
    steepest floor walked (degrees); ``snap``: how far down the floor is followed;
    ``skin``: the gap kept to surfaces; ``iterations``: sweeps per slide."""

    def __init__(self, positions: Any, *, radius: float = 0.4, height: float = 1.8,
                 step_height: float = 0.3, max_slope: float = 45.0, snap: float = 0.3,
                 skin: float = 0.01, iterations: int = 4) -> None:
        self.positions = _points(positions, "character positions").copy()
        for name, value in (("radius", radius), ("step_height", step_height),
                            ("snap", snap), ("skin", skin)):
            if not (np.isfinite(value) and value >= 0):
                raise MeshError(f"CharacterControllers {name} {value!r}: expected a finite "
                                "number >= 0")
        if not (np.isfinite(height) and height >= 2 * radius > 0):
            raise MeshError(f"CharacterControllers height {height!r}: expected a number >= "
                            f"2 * radius ({2 * radius}) and radius > 0")
        if not 0 <= max_slope < 90:
            raise MeshError(f"CharacterControllers max_slope {max_slope!r}: expected degrees "
                            "in 0..90")
        self.radius, self.height, self.step_height = float(radius), float(height), step_height
        self.max_slope, self.snap, self.skin = float(max_slope), float(snap), float(skin)
        self.iterations = int(iterations)
        self.walkable = float(np.cos(np.radians(max_slope)))
        n = len(self.positions)
        self.grounded = np.zeros(n, bool)
        self.floor_normal = np.full((n, 3), np.nan)
        self.floor_triangle = np.full(n, NONE, np.int64)

    def __len__(self) -> int:
        return len(self.positions)

    def segments(self, positions: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The capsules' axis end points (bottom, top)."""
        feet = self.positions if positions is None else positions
        return feet + UP * self.radius, feet + UP * (self.height - self.radius)

    def move(self, mesh: TriangleMesh, displacement: Any) -> None:
        """Move every character by its ``displacement`` ``(N, 3)`` (or one for all) against
        ``mesh``, sliding, stepping and snapping; updates the floor state."""
        d = _points(displacement, "character displacement", len(self))
        was_grounded = self.grounded.copy()
        up = d @ UP
        across = d - np.outer(up, UP)
        near = self._nearby(mesh, np.linalg.norm(across, axis=1) + np.abs(up))
        every = np.arange(len(self))
        pos = self._depenetrate(near, every, self.positions.copy())
        moved = self._slide(near, every, pos, across, walls_only=True)
        wanted = np.linalg.norm(across, axis=1)
        blocked = _progress(moved - pos, across) < wanted - self.skin  # a step may get farther
        step = was_grounded & (wanted > 0) & blocked
        if self.step_height > 0 and step.any():
            k = np.flatnonzero(step)
            stepped, ok = self._step(near, k, pos[k], across[k])
            farther = _progress(stepped - pos[k], across[k]) > \
                _progress(moved[k] - pos[k], across[k]) + self.skin
            take = ok & farther
            moved[k[take]] = stepped[take]
        final = self._slide(near, every, moved, np.outer(up, UP), walls_only=False)
        self.positions = final
        self._floor(near, was_grounded & (up <= 0))

    # the parts of a move -------------------------------------------------------------------

    def _nearby(self, mesh: TriangleMesh, reach: np.ndarray) -> Nearby:
        """The triangles near each character for the whole move: its capsule's box grown by
        how far it means to go and the skins, with room for a step above and a snap below (a
        sweep that leaves the box is still exact, through the mesh's own walk)."""
        p, q = self.segments()
        grow = (reach + 4 * self.skin + self.radius)[:, None]
        low = np.minimum(p, q) - grow - UP * self.snap
        high = np.maximum(p, q) + grow + UP * self.step_height
        return Nearby(mesh, low, high)

    def _cast(self, near: Nearby, rows: np.ndarray, pos: np.ndarray, motion: np.ndarray
              ) -> Any:
        p, q = self.segments(pos)
        return near.capsule_cast(rows, p, q, np.full(len(rows), self.radius), motion)

    def _depenetrate(self, near: Nearby, rows: np.ndarray, pos: np.ndarray) -> np.ndarray:
        """Push overlapping characters out, the deepest contact first (the lowest triangle
        among equals), a few rounds."""
        for _ in range(4):
            p, q = self.segments(pos)
            contacts = near.capsule_contacts(rows, p, q, np.full(len(rows), self.radius))
            deep = contacts.depth > 0
            if not deep.any():
                break
            shape, depth, normal = contacts.shape[deep], contacts.depth[deep], \
                contacts.normal[deep]
            order = np.lexsort((contacts.triangle[deep], -depth, shape))
            lead = order[np.r_[True, shape[order][1:] != shape[order][:-1]]]
            pos[shape[lead]] += normal[lead] * (depth[lead] + self.skin)[:, None]
        return pos

    def _slide(self, near: Nearby, rows: np.ndarray, pos: np.ndarray, motion: np.ndarray, *,
               walls_only: bool) -> np.ndarray:
        """Sweep and slide along what is hit; ``walls_only``: steep surfaces are taken as
        vertical walls (horizontal motion does not climb them)."""
        pos, left = pos.copy(), motion.copy()
        for _ in range(self.iterations):
            active = np.flatnonzero(np.linalg.norm(left, axis=1) > 1e-9)
            if not len(active):
                break
            m = left[active]
            hits = self._cast(near, rows[active], pos[active], m)
            hit = hits.hit
            t = np.where(hit, hits.fraction, 1.0)
            length = np.linalg.norm(m, axis=1)
            # stop skin short of the surface (along the motion), never going backwards
            with np.errstate(invalid="ignore", divide="ignore"):
                go = np.where(hit, np.maximum(t * length - self.skin, 0) / length, 1.0)
            pos[active] += m * go[:, None]
            rest = m * (1 - go)[:, None]
            n = np.where(hit[:, None], hits.normal, 0.0)
            steep = (n @ UP) < self.walkable
            if walls_only:  # steep or wall: its horizontal normal blocks; a floor is followed
                flat = n - np.outer(n @ UP, UP)
                norm = np.linalg.norm(flat, axis=1)
                wall = np.where(norm[:, None] > 1e-9, flat / np.maximum(norm, 1e-12)[:, None],
                                0.0)
                n = np.where(steep[:, None], wall, n)
            into = np.minimum(np.einsum("ij,ij->i", rest, n), 0)
            rest = rest - n * into[:, None]
            if not walls_only:  # a fall stops on walkable floor, slides down steep slopes
                rest = np.where((hit & ~steep)[:, None], 0.0, rest)
            left[active] = np.where(hit[:, None], rest, 0.0)
        return pos

    def _step(self, near: Nearby, rows: np.ndarray, pos: np.ndarray, across: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
        """Lift by step_height (as far as the ceiling lets), slide, set down: the positions
        and whether each landed on walkable floor."""
        lift = self._slide(near, rows, pos,
                           np.outer(np.full(len(pos), self.step_height), UP), walls_only=False)
        ahead = self._slide(near, rows, lift, across, walls_only=True)
        drop = (ahead - pos) @ UP + self.skin
        down = self._cast(near, rows, ahead, -np.outer(drop, UP))
        t = np.where(down.hit, down.fraction, 1.0)
        fall = np.maximum(t * drop - self.skin, 0)
        landed_at = ahead - np.outer(fall, UP)
        return landed_at, down.hit & self._stands(near, rows, landed_at)[0]

    def _floor(self, near: Nearby, snapping: np.ndarray) -> None:
        """What each character stands on, within skin (or snap distance for ``snapping``)."""
        reach = np.where(snapping, self.snap, 0) + 2 * self.skin
        every = np.arange(len(self))
        down = self._cast(near, every, self.positions, -np.outer(reach, UP))
        drop = np.where(down.hit, np.maximum(down.fraction * reach - self.skin, 0), 0)
        below = self.positions - np.outer(drop, UP)
        floor = down.hit & ((down.normal @ UP) >= self.walkable)  # on a walkable face
        normal = np.where(floor[:, None], down.normal, np.nan)
        triangle = np.where(floor, down.triangle, NONE)
        edge = np.flatnonzero(down.hit & ~floor)  # on an edge: the faces it touches decide
        if len(edge):
            floor[edge], normal[edge], triangle[edge] = self._stands(near, edge, below[edge])
        self.positions = np.where(floor[:, None], below, self.positions)
        self.grounded = floor
        self.floor_normal = np.where(floor[:, None], normal, np.nan)
        self.floor_triangle = np.where(floor, triangle, NONE)

    def _stands(self, near: Nearby, rows: np.ndarray, pos: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Whether the bottom sphere (grown by twice the skin) touches a walkable face below
        its centre, and the most upright such face's normal and triangle (an edge of a step
        counts as the step's top)."""
        centre = pos + UP * self.radius
        touch = near.capsule_contacts(rows, centre, centre,
                                      np.full(len(rows), self.radius + 2 * self.skin))
        a, b, c = near.mesh._corners(touch.triangle)
        n = np.cross(b - a, c - a)
        n /= np.maximum(np.linalg.norm(n, axis=1), 1e-300)[:, None]
        n *= np.where(n @ UP < 0, -1.0, 1.0)[:, None]
        below = (touch.point - centre[touch.shape]) @ UP < 0
        ok = below & (n @ UP >= self.walkable)
        shape, upright, tri_, n = touch.shape[ok], (n @ UP)[ok], touch.triangle[ok], n[ok]
        first = np.lexsort((tri_, -upright, shape))
        lead = first[np.r_[True, shape[first][1:] != shape[first][:-1]][: len(first)]]
        stands = np.zeros(len(pos), bool)
        normal = np.full((len(pos), 3), np.nan)
        triangle = np.full(len(pos), NONE, np.int64)
        stands[shape[lead]], normal[shape[lead]], triangle[shape[lead]] = True, n[lead], \
            tri_[lead]
        return stands, normal, triangle


def _progress(moved: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    """How far each character got along its wanted horizontal direction."""
    length = np.linalg.norm(wanted, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(length > 0, np.einsum("ij,ij->i", moved, wanted) / length, 0)
