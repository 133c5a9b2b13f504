"""sinewy fbx: the FBX front-end of the offline converter (ufbx in a worker process), over the
shared pipeline of ``sinewy.offline``.

The public names are exported here and imported on first use (``from sinewy.fbx import
convert_file``); the command line is ``sinewy fbx`` (also ``sinewy-fbx``, and ``sinewy convert``
for ``.fbx`` inputs), the plugin class ``FbxPlugin``. The version is the distribution's
(``sinewy plugins`` shows it).
"""

from sinewy.core.exports import exports

__getattr__, __dir__, __all__ = exports(__name__, {
    "convert": ["convert_file"], "errors": ["FbxError"], "plugin": ["FbxPlugin"],
})
