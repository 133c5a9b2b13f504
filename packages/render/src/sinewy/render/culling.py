"""Frustum culling by bounding spheres: what each view (a camera, a shadow map) draws.

A sphere is culled when it lies wholly outside one of the six planes of a view-projection
matrix (Gribb and Hartmann's planes, which hold for perspective and orthographic matrices).
"""

from __future__ import annotations

import numpy as np


def bounding_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """(centre, radius) of a sphere holding every point (centred on their bounding box)."""
    points = np.asarray(points, np.float64).reshape(-1, 3)
    if not len(points):
        return np.zeros(3), 0.0
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    return centre, float(np.linalg.norm(points - centre, axis=1).max())


def world_spheres(worlds: np.ndarray, centre: np.ndarray, radius: float
                  ) -> tuple[np.ndarray, np.ndarray]:
    """The sphere (``centre``, ``radius``) placed by each world matrix (N, 4, 4): centres
    (N, 3) and radii (N,) (scaled by each matrix's largest axis)."""
    centres = worlds[:, :3, :3] @ np.asarray(centre, np.float32) + worlds[:, :3, 3]
    scale = np.sqrt((worlds[:, :3, :3] ** 2).sum(axis=1).max(axis=1))
    return centres, radius * scale


def visible(view_projection: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Whether each sphere reaches inside the view of ``view_projection`` (bool (N,))."""
    m = np.asarray(view_projection, np.float64)
    planes = np.stack([m[3] + m[0], m[3] - m[0], m[3] + m[1], m[3] - m[1],
                       m[3] + m[2], m[3] - m[2]])
    planes /= np.maximum(np.linalg.norm(planes[:, :3], axis=1, keepdims=True), 1e-30)
    distances = centres @ planes[:, :3].T + planes[:, 3]
    return (distances >= -radii[:, None]).all(axis=1)


def runs(mask: np.ndarray) -> np.ndarray:
    """(start, length) of every run of True in ``mask`` (R, 2)."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return np.stack([starts, ends - starts], axis=1)
