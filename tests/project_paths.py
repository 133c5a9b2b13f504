"""Where the project and the shared assets are, for tests and their helpers (a plain module:
``from conftest import`` would find whichever package's conftest.py is first on sys.path)."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
FBX_DIR = SHARED / "assets" / "fbx"
FEATURES_DIR = SHARED / "assets" / "fbx-features"
