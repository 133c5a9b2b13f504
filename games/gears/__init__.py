"""sinewy gears: the 3D game folder run by ``sinewy run games/gears`` (see ``game.py``)."""
