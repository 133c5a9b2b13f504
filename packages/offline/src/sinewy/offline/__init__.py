"""sinewy offline: the pipeline every converter front-end shares (as ozz's offline library under
fbx2ozz and gltf2ozz): key reduction, geometry, the influence cut, the cache and its content
digest, batches in worker processes or on Dask, reports; and ``sinewy convert``, which picks the
front-end by extension.

The public names are exported here and imported on first use (``from sinewy.offline import
convert_batch``); the plugin class is ``OfflinePlugin``. Front-ends register a ``Frontend`` in
the ``sinewy.frontends`` entry points.
"""

from sinewy.core.exports import exports

__getattr__, __dir__, __all__ = exports(__name__, {
    "batch": ["convert_batch"], "convert": ["convert_raw"], "errors": ["ConvertError"],
    "frontends": ["Frontend", "frontend_for"], "merge": ["convert_with_clips"],
    "plugin": ["OfflinePlugin"], "scene": ["RawClip", "RawScene", "RawSkin"],
})
