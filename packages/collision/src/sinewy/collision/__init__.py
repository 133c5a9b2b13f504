"""sinewy collision: tight bounding spheres, a sphere hierarchy along the entity tree, one
vectorised broadphase, layers and masks, enter / stay / exit events, ray casts and a debug
draw. The plugin is :class:`sinewy.collision.plugin.CollisionPlugin`.

Import what you use from its module; this package module stays empty of imports.
"""

from importlib.metadata import version as _version

__version__ = _version("sinewy-collision")
