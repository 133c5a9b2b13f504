"""The one error type of the offline pipeline: a clear, one-line message that names the file."""

from __future__ import annotations

from sinewy.core.errors import SinewyError


class ConvertError(SinewyError):
    """Reading or converting a source file failed; ``str(error)`` is one line naming the file.
    Each front-end's error (``FbxError``, ``GltfError``) is a kind of it, so batches and
    commands report every front-end's failures alike."""
