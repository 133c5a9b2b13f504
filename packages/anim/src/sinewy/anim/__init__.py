"""sinewy anim: CPU clip sampling, world poses by depth level, linear blend skinning.

Modules: ``plugin`` (``AnimPlugin``, the ``Animator`` component), ``sampling`` (``ClipSampler``,
``Pose``, ``blend_poses``), ``pose`` (``Skeleton``), ``skinning``, ``cli`` (``sinewy anim``, also
``sinewy-anim``). Import what you use from its module; this package module imports nothing. The
version is the distribution's (``sinewy plugins`` shows it).
"""
