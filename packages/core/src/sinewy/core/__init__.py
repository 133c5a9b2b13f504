"""sinewy core: arena allocator, batch math, intrusive trees, columns, the App and its plugins,
the .snw asset format and the ``sinewy`` command.

Its main names are exported here and imported on first use: game code imports them from here,
the one face (``from sinewy.core import App, Stage, Order, Plugin``); the rest live in their
modules: ``math``, ``assets``, ``dlink``, ``tree``, ``schedule``, ``states``, ``paths``,
``fileio``, ``events``, ``console``, ``cli``. The version is the distribution's (``sinewy
plugins`` shows it).
"""

from sinewy.core.exports import exports

__getattr__, __dir__, __all__ = exports(__name__, {
    "alloc": ["Arena"],
    "app": ["App", "DespawnOnExit", "MissingResourceError", "OnEnter", "OnExit", "Order",
            "Stage", "Window", "in_state", "resolve_path"],
    "clock": ["Time"],
    "columns": ["Join", "Table", "TableRow"],
    "plugin": ["DefaultPlugins", "MinimalPlugins", "Plugin", "PluginError",
               "PluginGroup", "hookimpl"],
    "store": ["Store", "Watch"],
    "tree": ["TreeNode"],
    "dlink": ["DLink", "DList"],
})
