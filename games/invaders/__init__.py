"""sinewy invaders: the game folder run by ``sinewy run games/invaders`` (see ``game.py``)."""
