"""sinewy anim: CPU clip sampling, world poses by depth level, linear blend skinning.

The public names are exported here and imported on first use (``from sinewy.anim import
Animator``); the plugin class is ``AnimPlugin``, the command line ``sinewy anim`` (also
``sinewy-anim``). The version is the distribution's (``sinewy plugins`` shows it).
"""

from sinewy.core.exports import exports

__getattr__, __dir__, __all__ = exports(__name__, {
    "plugin": ["AnimPlugin", "Animator"],
    "pose": ["Skeleton"],
    "sampling": ["ClipSampler", "Pose", "blend_poses"],
})
