"""A third-party plugin: counts the frames it sees (filled in by the App work)."""
