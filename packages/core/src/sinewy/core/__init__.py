"""sinewy core: arena allocator, batch math, intrusive trees, columns, the App and its plugins.

Import what you use from its module (``from sinewy.core.app import App``); this package module
stays empty so that importing one part never pulls in the others.
"""

from typing import Any


def __getattr__(name: str) -> Any:
    """``__version__``, read from the installed distribution on first use (importlib.metadata
    is slow to import, and worker processes that only read files never need it)."""
    if name == "__version__":
        from importlib.metadata import version

        return version("sinewy-core")
    raise AttributeError(f"module 'sinewy.core' has no attribute {name!r}")
