"""sinewy profile: time per stage and per system, draw calls and GPU time, printed by ``sinewy
run --profile`` and shown live by an overlay (F3). The plugin class is ``ProfilePlugin``."""

from sinewy.core.exports import exports

__getattr__, __dir__, __all__ = exports(__name__, {
    "plugin": ["ProfilePlugin", "ProfileReport"],
})
