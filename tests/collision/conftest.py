"""Collision test fixtures (the helpers live in ``collision_support``)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # collision_support, shared by the test modules

from collision_support import bodies_app as _bodies_app


@pytest.fixture
def bodies_app():
    """(app, bodies table, log): an App whose colliders follow the ``bodies`` table."""
    return _bodies_app()
