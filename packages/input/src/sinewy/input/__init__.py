"""sinewy input: keyboard, mouse and gamepad state per frame, action maps, and live, scripted,
recorded and replayed input sources.

The public names are exported here and imported on first use (``from sinewy.input import
Actions``); the plugin class is ``InputPlugin``. The version is the distribution's (``sinewy
plugins`` shows it).
"""

from sinewy.core.exports import exports

__getattr__, __dir__, __all__ = exports(__name__, {
    "plugin": ["InputConfigError", "InputPlugin"],
    "state": ["InputState"],
    "actions": ["ActionMap", "ActionMapError", "Actions", "UnknownActionError", "load_action_map"],
    "events": ["CursorMove", "PadAxes", "PadConnect", "PadDisconnect", "Press", "Release", "Scroll",
               "Text"],
    "gamepad": ["GamepadSettings"],
    "keys": ["UnknownControlError"],
    "recording": ["InputFileError", "InputLog", "read_input_file", "write_input_file"],
    "sources": ["ActionSource", "Gamepads", "GlfwSource", "InputSource", "RecordingSource",
                "ScriptedSource"],
})
