"""Animation graphs and IK on many characters, in CPU time, each against the same numpy code
run per character (``bench_anim.py`` measures clips, compression and skinning).

- ``anim.graph.100``: 100 Mixamo characters (83 nodes; ``../shared/assets/fbx/mixamo``: the
  idle and the samba clips, the idle again at 1.5x as the third point), each a 1D blend space
  of 3 clips (speeds spread over the space) under the samba as an additive upper-body layer
  (masked to Spine1's subtree), and look-at on the neck and head; one frame is the batch's
  step, graph, aim, local and world matrices. joints/s, higher is better. Baseline: each
  character a player and aim pass of its own, stepped one after another (the same numpy code
  per character). Without the shared files: a synthetic 66-node skeleton whose clips animate
  every channel of every bone (``params["asset"]`` says which).
- ``anim.ik.1000``: two-bone IK over 1000 chains in one pass, chains/s. Baseline: the same
  kernel called once per chain.
"""

from __future__ import annotations

import os

# CPU time counts every thread: one BLAS thread, so that spinning helper threads of small
# matrix products on a shared machine are not charged to either side
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import sys
import tempfile
from pathlib import Path

import numpy as np
from _common import SHARED, best_time, record
from sinewy.anim import Animator, PoseBatch
from sinewy.anim.graph import Add, BlendSpace1D, ClipNode, Graph, Mask
from sinewy.anim.ik import AimIK, two_bone
from sinewy.anim.player import GraphPlayer
from sinewy.core.assets.synthetic import synthetic_asset

CHARACTERS = 100
CHAINS = 1000
DT = 1 / 60


def chain(nodes, length: int) -> list[int]:
    """The deepest parent chain of ``length`` bones."""
    parents = np.asarray(nodes.parents)
    for end in range(len(parents) - 1, 0, -1):
        path = [end]
        while len(path) < length and parents[path[-1]] > 1:
            path.append(int(parents[path[-1]]))
        if len(path) == length:
            return path[::-1]
    raise ValueError("no chain that long")


MIXAMO = SHARED / "assets" / "fbx" / "mixamo"


def workload(folder: Path) -> tuple[object, Graph, list[str], str]:
    """The asset, its graph, the look-at chain and the asset's name."""
    if (MIXAMO / "Idle.fbx").is_file() and (MIXAMO / "mixamo.fbx").is_file():
        from sinewy.core.assets import load_asset
        from sinewy.fbx.convert import convert_file

        for name in ("Idle", "mixamo"):
            convert_file(MIXAMO / f"{name}.fbx", folder / f"{name}.snw")
        asset, dance = (load_asset(folder / f"{n}.snw") for n in ("Idle", "mixamo"))
        if asset.nodes.names != dance.nodes.names:
            raise SystemExit("the two Mixamo files have different skeletons")
        idle, samba = asset.clips[0], dance.clips[0]
        space = [(0.0, ClipNode(idle)), (1.5, ClipNode(samba)), (4.0, ClipNode(idle, speed=1.5))]
        return asset, Graph(Add(BlendSpace1D("speed", space), ClipNode(samba, additive=True),
                                "wave", Mask(("mixamorig:Spine1",))),
                            parameters={"speed": 0.0, "wave": 1.0}), \
            ["mixamorig:Neck", "mixamorig:Head"], "mixamo Idle.fbx + mixamo.fbx"
    asset = synthetic_asset(vertices=50, bones=64, keys=64 * 3 * 40, clips=4, seed=11)
    names = [c.name for c in asset.clips]
    upper = asset.nodes.names[int(np.asarray(asset.nodes.parents)[chain(asset.nodes, 3)[0]])]
    graph = Graph(Add(BlendSpace1D("speed", [(0.0, names[0]), (1.5, names[1]),
                                             (4.0, names[2])]),
                      ClipNode(names[3], additive=True), "wave", Mask((upper,))),
                  parameters={"speed": 0.0, "wave": 1.0})
    return asset, graph, [asset.nodes.names[i] for i in chain(asset.nodes, 2)], "synthetic"


def crowd(asset, graph: Graph, look_chain: list[str], count: int,
          batch: PoseBatch) -> tuple[GraphPlayer, AimIK]:
    animators = [Animator.for_asset(asset) for _ in range(count)]
    player = GraphPlayer(graph, animators, batch=batch)
    look = AimIK(animators, look_chain, batch=batch, limit=1.2)
    return player, look


def graph_bench() -> None:
    with tempfile.TemporaryDirectory() as folder:
        asset, graph, look_chain, source = workload(Path(folder))
    joints = len(asset.nodes)
    speeds = np.linspace(0.0, 4.0, CHARACTERS)
    targets = np.random.default_rng(0).normal(size=(CHARACTERS, 3)) + np.array([0, 1.5, 2])

    batch = PoseBatch(compute_world=True)
    player, look = crowd(asset, graph, look_chain, CHARACTERS, batch)
    player.parameters["speed"][:] = speeds
    look.target[:] = targets

    singles = []
    for k in range(CHARACTERS):
        own = PoseBatch(compute_world=True)
        p, a = crowd(asset, graph, look_chain, 1, own)
        p.parameters["speed"][:] = speeds[k]
        a.target[:] = targets[k]
        singles.append(own)

    batched = best_time(lambda: batch.advance(DT), repeat=5, number=10)

    def one_by_one() -> None:
        for own in singles:
            own.advance(DT)

    separate = best_time(one_by_one, repeat=3, number=2)
    rate = CHARACTERS * joints / batched
    record("anim.graph.100", rate, "joints/s", "each character by the same numpy code",
           CHARACTERS * joints / separate,
           {"characters": CHARACTERS, "joints": joints, "asset": source,
            "frame_ms": batched * 1e3,
            "baseline_frame_ms": separate * 1e3, "clock": "process_time"})


def ik_bench() -> None:
    rng = np.random.default_rng(1)
    n = 4  # root, hip, knee, foot
    parents = np.array([-1, 0, 1, 2])
    translation = np.tile(np.float32([[0, 0, 0], [0, 1, 0], [0, -0.5, 0.05], [0, -0.5, -0.05]]),
                          (CHAINS, 1, 1))
    rotation = rng.normal(size=(CHAINS, n, 4)).astype(np.float32) * 0.2 + [0, 0, 0, 1]
    rotation /= np.linalg.norm(rotation, axis=2, keepdims=True)
    scale = np.ones((CHAINS, n, 3), np.float32)
    target = rng.normal(size=(CHAINS, 3)) * 0.4 + [0, 0.3, 0]
    pole = np.tile([0.0, 0.0, 1.0], (CHAINS, 1))
    weight = np.ones(CHAINS)
    work = rotation.copy()

    def batched() -> None:
        work[:] = rotation
        two_bone(translation, work, scale, parents, (1, 2, 3), target, pole, weight)

    def per_chain() -> None:
        work[:] = rotation
        for i in range(CHAINS):
            rows = slice(i, i + 1)
            two_bone(translation[rows], work[rows], scale[rows], parents, (1, 2, 3),
                     target[rows], pole[rows], weight[rows])

    one = best_time(batched, repeat=7, number=10)
    loop = best_time(per_chain, repeat=3, number=1)
    record("anim.ik.1000", CHAINS / one, "chains/s", "the same kernel once per chain",
           CHAINS / loop, {"chains": CHAINS, "pass_ms": one * 1e3, "loop_ms": loop * 1e3,
                           "clock": "process_time"})


def main() -> int:
    graph_bench()
    ik_bench()
    return 0


if __name__ == "__main__":
    sys.exit(main())
