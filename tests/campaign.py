"""Fuzz campaigns: a bounded part runs in every test run, the whole under ``SINEWY_LONG=1``.

Seeds rotate (one per day, so that CI explores new cases over time and a failure is repeatable
that day); ``SINEWY_SEED=N`` repeats a run. Hypothesis-driven campaigns draw their own seed per
run and print a reproduction on failure.
"""

from __future__ import annotations

import os
from datetime import date

LONG = os.environ.get("SINEWY_LONG") == "1"
SEED = int(os.environ.get("SINEWY_SEED") or date.today().toordinal())


def cases(long: int, bounded: int) -> int:
    """How many cases a campaign runs: ``long`` under SINEWY_LONG=1, else ``bounded``."""
    return long if LONG else bounded


def seed(offset: int = 0) -> int:
    """This run's seed for one campaign (``offset`` tells campaigns apart)."""
    return SEED + offset
