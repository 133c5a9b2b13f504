"""The FBX adapter: the only code that touches the ``ufbx`` binding (0.0.5, memory-unsafe:
docs/fbx.md, The ufbx binding), split by what it reads (``binding``: loading and the safety
rules; ``extraction``: the whole scene; ``meshes``; ``clips``; ``materials``).

``read_scene`` and ``read_info`` run the extraction in a spawned child process (one task per
child): a native crash becomes an ``FbxError`` for the caller, and the scenes that are never freed
die with the child. Inside the child the rules of docs/fbx.md (The ufbx binding) hold: every element
wrapper and every native list gets a large extra reference count before use, native lists are
read once by index, data is copied into numpy, and ``scene.free()`` is never called.
"""

from sinewy.core.exports import exports

__getattr__, __dir__, __all__ = exports(__name__, {
    "extraction": ["check_source", "describe", "extract", "read_info", "read_scene"],
})
