"""The App's frame profile: each system's and stage's wall time per frame, against what the
systems themselves spent (measured here with perf_counter around a busy wait)."""

from __future__ import annotations

import time

import numpy as np
import pytest
from sinewy.core.app import App, Stage
from sinewy.core.profile import FrameProfile

SPENT: dict[str, list[float]] = {}


def busy(seconds: float):
    """A system that spins ``seconds`` and notes, per frame, how long it took by its own clock."""
    def spin(app: App) -> None:
        start = time.perf_counter()
        while time.perf_counter() < start + seconds:
            pass
        SPENT.setdefault(spin.__qualname__, []).append(time.perf_counter() - start)
    spin.__qualname__ = f"spin_{int(seconds * 1e3)}ms"
    return spin


def test_profile_times_systems_and_stages() -> None:
    SPENT.clear()
    app = App(headless=True)
    app.add_system(busy(0.004), Stage.UPDATE)
    app.add_system(busy(0.001), Stage.UPDATE)
    app.add_system(busy(0.002), Stage.RENDER)
    app.profile = FrameProfile(window=16)
    app.run(frames=24)
    rows = {(r.stage, r.system): r for r in app.profile.rows()}
    four = next(r for (stage, name), r in rows.items() if name.endswith("spin_4ms"))
    one = next(r for (stage, name), r in rows.items() if name.endswith("spin_1ms"))
    # the last 16 frames of what each system measured itself (the busy machine may stretch it)
    for row, name in ((four, "spin_4ms"), (one, "spin_1ms")):
        own = np.array(SPENT[name][-16:]) * 1e3
        assert row.mean_ms == pytest.approx(own.mean(), rel=0.05, abs=0.05)
        assert row.p95_ms == pytest.approx(np.percentile(own, 95), rel=0.05, abs=0.05)
    assert four.stage == "UPDATE" and four.mean_ms > one.mean_ms >= 1.0
    update = rows[("UPDATE", "")]
    assert update.mean_ms == pytest.approx(four.mean_ms + one.mean_ms, rel=1e-9)
    order = [key for key in rows if key[0] == "UPDATE"]
    assert order[0] == ("UPDATE", "") and order[1][1].endswith("spin_4ms")  # slowest first
    frame_mean, _ = app.profile.frame_ms()
    assert frame_mean >= 7.0 and 0 < four.share < 1 and four.share > one.share
    assert sum(r.share for r in app.profile.rows() if not r.system) <= 1.0 + 1e-9
    assert app.profile.frames == 24 and app.profile.frame_seconds.shape == (16,)  # a ring
    text = app.profile.table()
    assert "profile of the last 16 frames" in text and "spin_4ms" in text and "UPDATE" in text


def test_no_profile_is_the_default() -> None:
    app = App(headless=True)
    app.run(frames=2)
    assert app.profile is None


def test_an_empty_profile_has_no_rows() -> None:
    profile = FrameProfile()
    assert profile.rows() == [] and profile.frame_ms() == (0.0, 0.0)
    with pytest.raises(ValueError, match="window"):
        FrameProfile(window=0)
    assert np.all(profile.frame_seconds == 0)
