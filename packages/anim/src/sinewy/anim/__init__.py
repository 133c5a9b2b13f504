"""sinewy anim: clips sampled in one batched pass, world poses by depth level, linear blend
skinning on the CPU (numpy, needs only sinewy-core) or the GPU (compute shaders, with
sinewy-render: ``pip install 'sinewy-anim[render]'``), and assets spawned into an App.

    from sinewy.anim import spawn_asset
    hero = spawn_asset(app, "hero.snw", clip="walk")
    hero.animator.play("run", crossfade=0.3)
    crowd = GraphPlayer.in_app(app, load_graph("hero.graph.toml"), heroes)  # graphs, IK, ...

The public names are exported here and imported on first use (``from sinewy.anim import
Animator``); ``spawn_asset``, ``AssetInstance``, ``GpuSkinning`` and ``BoneOverlay`` import
sinewy-render. The plugin class is ``AnimPlugin``, the command line ``sinewy anim`` (also
``sinewy-anim``; the viewer is also ``sinewy view``).
"""

from sinewy.core.exports import exports

__getattr__, __dir__, __all__ = exports(__name__, {
    "animator": ["Animator"],
    "batch": ["PoseBatch"],
    "clips": ["AnimError", "decoded", "find_clip"],
    "events": ["AnimEvent"],
    "gpu": ["GpuSkinning"],
    "graph": ["Add", "Blend", "BlendSpace1D", "BlendSpace2D", "ClipNode", "Graph", "Layer",
              "Mask", "RootMotion", "StateMachine", "Transition"],
    "graphfile": ["GraphFileError", "load_graph"],
    "ik": ["AimIK", "TwoBoneIK"],
    "overlay": ["BoneOverlay"],
    "player": ["GraphPlayer"],
    "plugin": ["AnimPlugin"],
    "pose": ["Skeleton"],
    "sampling": ["ClipSampler", "Pose", "blend_poses"],
    "skinning": ["MeshSkinner", "mesh_positions"],
    "spawn": ["AssetInstance", "spawn_asset"],
})
