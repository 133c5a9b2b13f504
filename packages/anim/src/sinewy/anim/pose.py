"""From a local-TRS pose to model-space (world) matrices, by depth level.

``world[i] = world[parents[i]] @ local[i]``: nodes are in depth order and the ``levels`` table
gives each depth level's rows, so each level is one batched matrix product over all its nodes.
"""

from __future__ import annotations

import numpy as np
from sinewy.core.assets import Nodes
from sinewy.core.math import WorldPass, trs_compose

from .sampling import Pose


class Skeleton:
    """A node hierarchy ready for posing: parents and levels, with preallocated matrices."""

    def __init__(self, nodes: Nodes) -> None:
        self.nodes = nodes
        self.parents = np.asarray(nodes.parents, dtype=np.intp)
        self.levels = [(int(a), int(b)) for a, b in np.asarray(nodes.levels)]
        self.local = np.zeros((len(nodes), 4, 4), dtype=np.float32)
        self.world = np.zeros((len(nodes), 4, 4), dtype=np.float32)
        self._world_pass = WorldPass(self.local, self.parents, self.levels, self.world)

    def __len__(self) -> int:
        return len(self.nodes)

    def rest_pose(self) -> Pose:
        """A new pose holding the un-animated scene."""
        return Pose.rest(self.nodes)

    def pose_world(self, pose: Pose) -> np.ndarray:
        """World matrices ``(N, 4, 4)`` of ``pose`` (into ``self.world``, which is returned)."""
        trs_compose(pose.translation, pose.rotation, pose.scale, out=self.local)
        return self._world_pass.run()


