"""offline test settings: the shared helper modules of this folder (``test_reduce``'s
skeletons), and the glTF tests' ``gltf_build`` to build glTF files."""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "gltf"))
