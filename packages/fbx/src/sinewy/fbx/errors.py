"""The one error type of the converter: a clear, one-line message that names the file."""

from __future__ import annotations

from sinewy.core.errors import SinewyError


class FbxError(SinewyError):
    """Reading or converting an FBX file failed; ``str(error)`` is one line naming the file."""
