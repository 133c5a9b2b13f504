"""sinewy fbx: the offline FBX -> .snw converter (ufbx in a worker process, local or Dask
batches).

The public names are exported here and imported on first use (``from sinewy.fbx import
convert_file``); the command line is ``sinewy fbx`` (also ``sinewy-fbx``), the plugin class
``FbxPlugin``. The version is the distribution's (``sinewy plugins`` shows it).
"""

from sinewy.core.exports import exports

__getattr__, __dir__, __all__ = exports(__name__, {
    "batch": ["convert_batch"], "convert": ["convert_file"],
    "errors": ["FbxError"],
    "plugin": ["FbxPlugin"],
})
