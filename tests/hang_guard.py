"""``raised_within``: run a call that must not hang (opening a FIFO, say) in a thread, so that
a hang fails the test instead of stopping the run."""

from __future__ import annotations

import threading
from collections.abc import Callable

import pytest


def raised_within(call: Callable[[], object], seconds: float = 10.0) -> BaseException | None:
    """What ``call()`` raised (None when it returned); fails the test when it is still running
    after ``seconds``."""
    raised: list[BaseException | None] = [None]

    def run() -> None:
        try:
            call()
        except BaseException as error:  # handed to the test
            raised[0] = error

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(seconds)
    if thread.is_alive():
        pytest.fail(f"still running after {seconds:g} s: a hang")
    return raised[0]
