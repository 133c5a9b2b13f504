"""``SinewyError``: the one root of the engine's errors. Every error class of every package also
keeps its standard base (``ValueError``, ``OSError``, ...), so ``except ValueError`` still
catches a bad value, and ``except SinewyError`` catches whatever the engine raised itself."""


class SinewyError(Exception):
    """An error the engine raised on purpose, with a message naming what was wrong."""
