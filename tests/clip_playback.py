"""A clip as the runtime plays it, at each of its frames (tests and benchmarks compare that with
the raw keys through ``clip_error``)."""

from __future__ import annotations

import numpy as np
from sinewy.anim.sampling import ClipSampler, Pose
from sinewy.core.assets import Clip, Nodes


def played(clip: Clip, nodes: Nodes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Local T, R, S ``(F, N, ·)`` of ``clip`` at each of its frames through ``ClipSampler``
    (forward playback from the rest pose, as the ``Animator`` plays it)."""
    sampler = ClipSampler(clip, len(nodes))
    pose = Pose.rest(nodes)
    out: tuple[list, list, list] = ([], [], [])
    for f in range(clip.frames):
        sampler.sample(f / clip.sample_rate, pose)
        for rows, values in zip(out, (pose.translation, pose.rotation, pose.scale), strict=True):
            rows.append(values.copy())
    t, r, s = (np.stack(rows) for rows in out)
    return t, r, s
