"""sinewy input: keyboard and mouse state per frame, action maps, and live, scripted, recorded
and replayed input sources.

The public names are exported here and imported on first use (``from sinewy.input import
Actions``); the plugin class is ``InputPlugin``. The version is the distribution's (``sinewy
plugins`` shows it).
"""

from sinewy.core.exports import exports

__getattr__, __dir__, __all__ = exports(__name__, {
    "plugin": ["InputConfigError", "InputPlugin"],
    "state": ["InputState"],
    "actions": ["ActionMapError", "Actions", "UnknownActionError", "load_action_map"],
    "events": ["CursorMove", "Press", "Release", "Scroll", "Text"],
    "keys": ["UnknownControlError"],
    "recording": ["InputFileError", "InputLog", "read_input_file", "write_input_file"],
    "sources": ["GlfwSource", "InputSource", "RecordingSource", "ScriptedSource"],
})
