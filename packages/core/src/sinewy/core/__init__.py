"""sinewy core: arena allocator, batch math, intrusive trees, columns, the App and its plugins,
the .snw asset format and the ``sinewy`` command.

Modules: ``app`` (``App``, stages, order labels, states, resources), ``plugin`` (``Plugin``,
``hookimpl``, discovery, plugin sets; ``CorePlugin``), ``hookspecs``, ``schedule``, ``states``,
``columns`` (``Table``), ``alloc`` (``Arena``), ``math``, ``dlink``, ``tree``, ``assets``,
``paths``, ``fileio``, ``clock``, ``events``, ``console``, ``cli``. Import what you use from its
module; this package module imports nothing, so that importing one part never pulls in the
others. The version is the distribution's (``sinewy plugins`` shows it).
"""
