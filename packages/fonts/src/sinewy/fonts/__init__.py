"""sinewy fonts: glyph atlases from TrueType/OpenType and BMFont files, a built-in pixel font,
and ``Text`` components drawn as pooled, instanced glyphs.

The public names are exported here and imported on first use (``from sinewy.fonts import
Text``); the plugin class is ``FontsPlugin``. The version is the distribution's (``sinewy
plugins`` shows it).
"""

from sinewy.core.exports import exports

__getattr__, __dir__, __all__ = exports(__name__, {
    "atlas": ["PRINTABLE_ASCII", "Font", "FontError", "GlyphImage", "load_font"],
    "layout": ["Layout"],
    "plugin": ["FontsPlugin"],
    "text": ["Glyph", "GlyphPool", "Text", "Texts"],
})
