"""sinewy input: keyboard and mouse state per frame, action maps, and live, scripted, recorded
and replayed input sources. The plugin is :class:`sinewy.input.plugin.InputPlugin`.

Import what you use from its module; this package module stays empty of imports.
"""

from importlib.metadata import version as _version

__version__ = _version("sinewy-input")
