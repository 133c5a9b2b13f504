"""sinewy gltf: the glTF 2.0 front-end of the offline converter (``.glb``/``.gltf`` -> ``.snw``
through the shared pipeline of ``sinewy.offline``: the same key reduction, influence cut and
writer as FBX files).

The public names are exported here and imported on first use (``from sinewy.gltf import
convert_file``); the command line is ``sinewy gltf`` (also ``sinewy-gltf``), and ``sinewy
convert`` picks this front-end for ``.glb``/``.gltf`` inputs.
"""

from sinewy.core.exports import exports

__getattr__, __dir__, __all__ = exports(__name__, {
    "convert": ["convert_file"], "errors": ["GltfError"], "extraction": ["read_scene"],
    "plugin": ["GltfPlugin"],
})
