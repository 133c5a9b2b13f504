"""KHR_draco_mesh_compression: a primitive's attributes and triangles decoded from its Draco
buffer view with DracoPy (the ``draco`` extra). The primitive's accessors still give each
attribute's type and ``normalized``; the decoded data replaces their (absent) buffer views."""

from __future__ import annotations

from typing import Any

import numpy as np

from .document import Document, _normalize

EXTENSION = "KHR_draco_mesh_compression"
#: The extra that reads it, named when DracoPy is missing.
EXTRA = "pip install 'sinewy-gltf[draco]'"


def available() -> bool:
    """Whether DracoPy can be imported."""
    try:
        import DracoPy  # noqa: F401
    except ImportError:
        return False
    return True


class DracoPrimitive:
    """The decoded Draco data of one primitive: ``attribute(name)`` and ``indices``."""

    def __init__(self, doc: Document, extension: Any, attributes: dict[str, Any],
                 where: str) -> None:
        field = f"{where}.extensions.{EXTENSION}"
        if not isinstance(extension, dict) or not isinstance(extension.get("attributes"), dict):
            raise doc.fail(field, "expected an object with bufferView and attributes")
        try:
            import DracoPy
        except ImportError:
            raise doc.fail(field, f"Draco-compressed, which takes DracoPy: {EXTRA}") from None
        data = doc.view_bytes(extension.get("bufferView"), f"{field}.bufferView")
        try:
            self.mesh = DracoPy.decode(data)
        except Exception as error:  # DracoPy raises its own types for corrupt data
            raise doc.fail(f"{field}.bufferView", f"not a Draco mesh ({error})") from None
        self.doc, self.where, self.field = doc, where, field
        self.ids, self.accessors = extension["attributes"], attributes
        faces = getattr(self.mesh, "faces", None)
        self.indices = None if faces is None or not len(faces) else \
            np.asarray(faces, np.int64).reshape(-1)

    def attribute(self, name: str) -> np.ndarray | None:
        """A decoded attribute ``(V, width)``, or None when the primitive has none by that
        name in Draco (the caller then reads its accessor)."""
        if name not in self.ids:
            return None
        found = self.mesh.get_attribute_by_unique_id(self.ids[name])
        if found is None:
            raise self.doc.fail(f"{self.field}.attributes.{name}",
                                f"unique id {self.ids[name]!r} is not in the Draco data")
        values = np.asarray(found["data"])
        values = values.reshape(len(values), -1)
        accessor = self.doc.item("accessors", self.accessors.get(name),
                                 f"{self.where}.attributes.{name}")
        if accessor.get("normalized") is True and values.dtype.kind in "iu":
            return _normalize(values)
        if values.dtype.kind == "f" and not np.isfinite(values).all():
            raise self.doc.fail(f"{self.field}.attributes.{name}", "NaN or infinite values")
        return values
