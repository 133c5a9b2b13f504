"""sinewy anim: clips sampled in one batched pass, world poses by depth level, linear blend
skinning on the CPU (numpy, needs only sinewy-core) or the GPU (compute shaders, with
sinewy-render: ``pip install sinewy-anim[render]``), and assets spawned into an App.

    from sinewy.anim import spawn_asset
    hero = spawn_asset(app, "hero.snw", clip="walk")
    hero.animator.play("run", crossfade=0.3)

Modules: ``animator`` (``Animator``), ``batch`` (``PoseBatch``), ``sampling`` (``ClipSampler``,
``Pose``, ``blend_poses``), ``pose`` (``Skeleton``), ``clips`` (``find_clip``), ``skinning``
(CPU), ``gpu`` (compute shaders), ``spawn`` (``spawn_asset``), ``plugin`` (``AnimPlugin``),
``viewer`` (``sinewy view``), ``cli`` (``sinewy-anim``).
"""

from importlib.metadata import version as _version
from typing import Any

__version__ = _version("sinewy-anim")  # before the modules: the plugin reads it

from sinewy.anim.animator import Animator
from sinewy.anim.batch import PoseBatch
from sinewy.anim.clips import AnimError, decoded, find_clip
from sinewy.anim.plugin import AnimPlugin
from sinewy.anim.pose import Skeleton
from sinewy.anim.sampling import ClipSampler, Pose, blend_poses
from sinewy.anim.skinning import MeshSkinner, mesh_positions

#: Names that need sinewy-render, imported on first use.
_WITH_RENDER = {"spawn_asset": "sinewy.anim.spawn", "AssetInstance": "sinewy.anim.spawn",
                "GpuSkinning": "sinewy.anim.gpu"}

__all__ = [
    "AnimError",
    "AnimPlugin",
    "Animator",
    "AssetInstance",
    "ClipSampler",
    "GpuSkinning",
    "MeshSkinner",
    "Pose",
    "PoseBatch",
    "Skeleton",
    "blend_poses",
    "decoded",
    "find_clip",
    "mesh_positions",
    "spawn_asset",
]


def __getattr__(name: str) -> Any:
    module = _WITH_RENDER.get(name)
    if module is None:
        raise AttributeError(f"module 'sinewy.anim' has no attribute {name!r}")
    import importlib

    try:
        return getattr(importlib.import_module(module), name)
    except ModuleNotFoundError as error:
        if (error.name or "").startswith(("sinewy.render", "moderngl")):
            raise ImportError(f"sinewy.anim.{name} draws through sinewy-render: "
                              "pip install 'sinewy-anim[render]'") from error
        raise
