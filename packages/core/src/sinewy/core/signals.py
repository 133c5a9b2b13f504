"""Stopping a run cleanly from outside: SIGTERM and SIGINT ask the App to stop at the next frame
boundary, so its shutdown still writes what it writes (a recording, recorded input, a hi-score)
and closes the window."""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

STOPPING = (signal.SIGTERM, signal.SIGINT)


@contextmanager
def stop_on_signals(app: Any) -> Iterator[None]:
    """While inside, SIGTERM and SIGINT call ``app.exit()`` and set ``app.stop_signal``; a
    second SIGINT interrupts at once (``KeyboardInterrupt``). Only the main thread can take
    signals; a signal that is ignored (a background job's SIGINT) stays ignored."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(number: int, _frame: Any) -> None:
        if number == signal.SIGINT and app.stop_signal == signal.SIGINT:
            raise KeyboardInterrupt
        app.stop_signal = number
        app.exit()

    previous = {number: signal.getsignal(number) for number in STOPPING}
    for number, handler in previous.items():
        if handler is not signal.SIG_IGN:
            signal.signal(number, stop)
    try:
        yield
    finally:
        for number, handler in previous.items():
            if handler is not signal.SIG_IGN:
                signal.signal(number, handler)
