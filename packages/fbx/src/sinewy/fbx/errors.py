"""The one error type of the FBX front-end: a clear, one-line message that names the file."""

from __future__ import annotations

from sinewy.offline.errors import ConvertError


class FbxError(ConvertError):
    """Reading or converting an FBX file failed; ``str(error)`` is one line naming the file."""
