"""tests/core: its helper modules (asset_forgery) are imported by name from this folder."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
