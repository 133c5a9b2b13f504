"""sinewy anim: CPU clip sampling, world poses by depth level, linear blend skinning.

Modules: ``sampling`` (``ClipSampler``, ``Pose``, ``blend_poses``), ``pose`` (``Skeleton``),
``skinning``, ``plugin`` (``AnimPlugin``, the ``Animator`` component), ``cli`` (``sinewy-anim``).
"""

from importlib.metadata import version as _version

__version__ = _version("sinewy-anim")
