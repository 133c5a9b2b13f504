"""sinewy-fonts: glyph atlases from TrueType/OpenType and BMFont files, a built-in pixel font,
and ``Text`` components drawn as pooled, instanced glyphs."""

from sinewy.fonts.atlas import PRINTABLE_ASCII, Font, FontError, GlyphImage, load_font
from sinewy.fonts.layout import Layout, layout
from sinewy.fonts.plugin import FontsPlugin
from sinewy.fonts.text import Glyph, GlyphPool, Text, Texts

__all__ = [
    "PRINTABLE_ASCII",
    "Font",
    "FontError",
    "FontsPlugin",
    "Glyph",
    "GlyphImage",
    "GlyphPool",
    "Layout",
    "Text",
    "Texts",
    "layout",
    "load_font",
]
