"""Test levels built from boxes in plain numpy: a floor, ramps, steps and walls."""

from __future__ import annotations

import numpy as np

_CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
_FACES = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                   [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])


def rotation_z(degrees: float) -> np.ndarray:
    a = np.radians(degrees)
    return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])


def rotation_y(degrees: float) -> np.ndarray:
    a = np.radians(degrees)
    return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])


class Level:
    """Boxes gathered into one triangle soup."""

    def __init__(self) -> None:
        self.positions: list[np.ndarray] = []
        self.triangles: list[np.ndarray] = []
        self._count = 0

    def box(self, centre, half, rotation=None) -> Level:
        rot = np.eye(3) if rotation is None else rotation
        p = (_CORNERS * half) @ rot.T + centre
        self.positions.append(p)
        self.triangles.append(_FACES + self._count)
        self._count += len(p)
        return self

    def floor(self, size: float = 40.0) -> Level:
        return self.box((0, -0.5, 0), (size, 0.5, size))

    def ramp(self, degrees: float, start_x: float, length: float = 8.0) -> Level:
        """A slab rising along +x from the floor at ``start_x``."""
        a = np.radians(degrees)
        centre = (start_x + np.cos(a) * length / 2, np.sin(a) * length / 2 - 0.25 * np.cos(a),
                  0)
        return self.box(centre, (length / 2, 0.25, 4), rotation_z(degrees))

    def step(self, height: float, start_x: float) -> Level:
        return self.box((start_x + 5, height / 2, 0), (5, height / 2, 4))

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        return np.concatenate(self.positions), np.concatenate(self.triangles)
