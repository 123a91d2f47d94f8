"""The polling helpers the other tests wait with."""

from __future__ import annotations

import time

import pytest

from polling import holds_for, wait_until


def test_wait_until_returns_the_first_truthy_value_as_soon_as_it_comes():
    calls = []

    def third_time() -> int:
        calls.append(time.monotonic())
        return len(calls) if len(calls) >= 3 else 0

    t0 = time.monotonic()
    assert wait_until(third_time, 5.0, "the third call", period_s=0.01) == 3
    assert len(calls) == 3
    assert time.monotonic() - t0 < 1.0  # returned at once, not at the deadline


def test_wait_until_fails_at_the_deadline_naming_what_and_the_last_value():
    t0 = time.monotonic()
    with pytest.raises(AssertionError, match=r"waited 0.1 s for the door to open; last value: \[\]"):
        wait_until(list, 0.1, "the door to open")
    assert 0.1 <= time.monotonic() - t0 < 1.0


def test_holds_for_checks_all_along_the_window():
    t0 = time.monotonic()
    checks = holds_for(lambda: True, 0.1, "always", period_s=0.01)
    assert time.monotonic() - t0 >= 0.1
    assert checks >= 3  # polled inside the window, not only at its ends
    deadline = time.monotonic() + 0.05
    with pytest.raises(AssertionError, match=r"^still: broken after 0\.\d{3} s of 1\.0 s; value: False$"):
        holds_for(lambda: time.monotonic() < deadline, 1.0, "still")
    assert time.monotonic() < deadline + 0.9  # failed when broken, not at the window's end
