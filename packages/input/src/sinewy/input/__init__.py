"""sinewy input: keyboard and mouse state per frame, action maps, and live, scripted, recorded
and replayed input sources.

Modules: ``plugin`` (``InputPlugin``), ``state`` (``InputState``), ``actions`` (``Actions``),
``events``, ``keys``, ``sources``, ``recording``, ``replay``. Import what you use from its
module; this package module imports nothing. The version is the distribution's (``sinewy
plugins`` shows it).
"""
