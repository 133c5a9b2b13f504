"""fbx test settings: the shared helper modules of this folder."""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
# The shared helpers (fbx_playback) are imported by name from this folder.
sys.path.insert(0, str(HERE))
