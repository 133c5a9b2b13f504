"""ReplayClock: the recorded frame times, as change points."""

import pytest
from sinewy.input.replay import ReplayClock


def test_replay_clock_ticks_the_recorded_times_and_rewinds():
    clock = ReplayClock([(2, 0.5), (4, 0.25)], default=0.1)
    clock.start()
    assert [clock.tick() for _ in range(7)] == [0.1, 0.1, 0.5, 0.5, 0.25, 0.25, 0.25]
    clock.start()
    assert clock.tick() == 0.1


def test_replay_clock_needs_a_positive_default():
    with pytest.raises(ValueError, match="default dt must be > 0"):
        ReplayClock([], default=0.0)
