"""sinewy fbx: the offline FBX -> .snw converter (ufbx in a worker process, local or Dask
batches).

Modules: ``plugin`` (``FbxPlugin``), ``cli`` (``sinewy fbx``, also ``sinewy-fbx``), ``convert``
(``convert_file``, ``convert_batch``) and the steps it runs. Import what you use from its module;
this package module imports nothing. The version is the distribution's (``sinewy plugins`` shows
it).
"""
