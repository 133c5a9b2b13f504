"""sinewy core: arena allocator, batch math, intrusive trees, columns, the App and its plugins,
the .snw asset format and the ``sinewy`` command.

Its main names are exported here and imported on first use (``from sinewy.core import App``);
the rest live in their modules: ``math``, ``assets``, ``dlink``, ``tree``, ``schedule``,
``states``, ``paths``, ``fileio``, ``events``, ``console``, ``cli``. The version is the
distribution's (``sinewy plugins`` shows it).
"""

from sinewy.core.exports import exports

__getattr__, __dir__, __all__ = exports(__name__, {
    "alloc": ["Arena"],
    "app": ["App", "DespawnOnExit", "OnEnter", "OnExit", "Order", "Stage", "Window", "in_state"],
    "clock": ["Time"],
    "columns": ["Table", "TableRow"],
    "plugin": ["DefaultPlugins", "HeadlessPlugins", "MinimalPlugins", "Plugin", "hookimpl"],
    "tree": ["TreeNode"],
    "dlink": ["DLink", "DList"],
})
