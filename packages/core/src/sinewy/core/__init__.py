"""sinewy core: arena allocator, batch math, intrusive trees, columns, the App and its plugins.

Import what you use from its module (``from sinewy.core.app import App``); this package module
stays empty so that importing one part never pulls in the others.
"""

from importlib.metadata import version as _version

__version__ = _version("sinewy-core")
