"""The one error type of the glTF front-end: a clear, one-line message naming the file."""

from __future__ import annotations

from sinewy.offline.errors import ConvertError


class GltfError(ConvertError):
    """Reading or converting a glTF file failed; ``str(error)`` is one line naming the file and
    the field. A kind of the offline pipeline's error, so batches and commands report it as
    they report an FBX file's."""
