"""Waiting in tests: poll a condition until it holds or a deadline passes, never a bare sleep.

A fixed ``time.sleep`` is either too short on a loaded machine (a flaky failure) or
longer than needed everywhere else (a slow suite). ``wait_until`` returns as soon as
the condition holds and fails with a message naming what it waited for.
``holds_for`` is the other half: a property that must stay true over a window
(an arm that stays still, a queue that stays empty) is checked all along the window,
not only at its end.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

__all__ = ["holds_for", "wait_until"]

T = TypeVar("T")

POLL_PERIOD_S = 0.005


def _satisfied(value: object) -> bool:
    """None and falsy values go on waiting; anything else (True, a frame, a numpy array) ends the wait."""
    if value is None:
        return False
    try:
        return bool(value)
    except ValueError:  # a numpy array of several elements has no truth value: being returned is the answer
        return True


def wait_until(condition: Callable[[], T | None], timeout_s: float, what: str, period_s: float = POLL_PERIOD_S) -> T:
    """Calls ``condition`` every ``period_s`` until it returns a truthy value, and returns that value.

    Args:
        condition: a function of no arguments; a truthy result (or any array) ends the wait.
        timeout_s: how long to wait at most, s (wall clock).
        what: what is awaited, for the failure message ("J1 at 30 deg/s").
        period_s: time between two calls, s.

    Returns:
        The first truthy value ``condition`` returned.

    Raises:
        AssertionError: ``condition`` stayed falsy for ``timeout_s``; names ``what`` and the last value.
    """
    deadline = time.monotonic() + timeout_s
    while True:
        value = condition()
        if value is not None and _satisfied(value):
            return value
        if time.monotonic() >= deadline:
            raise AssertionError(f"waited {timeout_s} s for {what}; last value: {value!r}")
        time.sleep(period_s)


def holds_for(condition: Callable[[], object], duration_s: float, what: str, period_s: float = POLL_PERIOD_S) -> int:
    """Checks that ``condition`` stays truthy at every poll for ``duration_s``.

    Args:
        condition: a function of no arguments that must stay truthy.
        duration_s: length of the window, s (wall clock).
        what: the property, for the failure message ("the arm stays still").
        period_s: time between two calls, s.

    Returns:
        How many times ``condition`` was checked (the last check is at or after the window's end).

    Raises:
        AssertionError: ``condition`` was falsy once; names ``what``, when and the value.
    """
    start = time.monotonic()
    checks = 0
    while True:
        now = time.monotonic()
        value = condition()
        checks += 1
        if not _satisfied(value):
            raise AssertionError(f"{what}: broken after {now - start:.3f} s of {duration_s} s; value: {value!r}")
        if now - start >= duration_s:
            return checks
        time.sleep(min(period_s, max(0.0, start + duration_s - now)))
