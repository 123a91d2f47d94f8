"""SimClock: simulated time that advances the world when it sleeps.

``sleep(dt)`` integrates every attached stepper (the robot, ...) in fixed
substeps (``world.substep_s``) and fires scheduled events (``call_at``) on the
way. In real-time mode ``sleep`` also waits the matching wall time. For the
protocol twin, ``start_background()`` runs the world from a thread at wall
rate; every step holds the world's lock, so commands and reads from other
threads stay consistent.
"""

from __future__ import annotations

import heapq
import itertools
import threading
import time
from collections.abc import Callable
from typing import Protocol

from servonet.errors import SimError

__all__ = ["SimClock", "Stepper"]


class Stepper(Protocol):
    """Something the clock integrates: ``step(dt_s, t_s)`` advances it to ``t_s``."""

    def step(self, dt_s: float, t_s: float) -> None:
        """Advances by ``dt_s`` to the time ``t_s``, s."""


class SimClock:
    """Simulated clock (implements :class:`servonet.devices.Clock`).

    Args:
        lock: lock shared with the world (``SimWorld.lock``); held while stepping.
        substep_s: fixed integration step, s.
        realtime: if True, ``sleep`` also waits wall time (1 sim s per wall s).
    """

    def __init__(self, lock: threading.RLock, substep_s: float = 0.002, realtime: bool = False):
        if not substep_s > 0:
            raise SimError(f"world.substep_s must be > 0, got {substep_s}")
        self.lock = lock
        self.substep_s = float(substep_s)
        self.realtime = bool(realtime)
        self._t = 0.0
        self._steppers: list[Stepper] = []
        self._events: list[tuple[float, int, Callable[[], None]]] = []
        self._seq = itertools.count()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()

    def attach(self, stepper: Stepper) -> None:
        """Adds a stepper integrated on every substep (in attach order)."""
        with self.lock:
            self._steppers.append(stepper)

    def now(self) -> float:
        """Simulated time, s."""
        return self._t

    def call_at(self, t_s: float, fn: Callable[[], None]) -> None:
        """Schedules ``fn()`` to run when simulated time reaches ``t_s`` (s).

        Events at or before the current time run at the next step. Events run
        under the world lock, before the substep that crosses ``t_s``.
        """
        with self.lock:
            heapq.heappush(self._events, (float(t_s), next(self._seq), fn))

    def _fire_due(self) -> None:
        while self._events and self._events[0][0] <= self._t + 1e-12:
            _, _, fn = heapq.heappop(self._events)
            fn()

    def advance(self, duration_s: float) -> None:
        """Advances simulated time by ``duration_s`` in substeps (no wall wait)."""
        if duration_s <= 0:
            return
        t_end = self._t + duration_s
        while self._t < t_end - 1e-12:
            with self.lock:
                self._fire_due()
                h = min(self.substep_s, t_end - self._t)
                t_next = self._t + h
                for stepper in self._steppers:
                    stepper.step(h, t_next)
                self._t = t_next
        with self.lock:
            self._fire_due()

    def sleep(self, duration_s: float) -> None:
        """Lets ``duration_s`` pass: steps the world (and waits wall time if real-time).

        With a background thread running, only waits wall time: the thread
        advances the world.
        """
        if duration_s <= 0:
            return
        if self.running_in_background:
            time.sleep(duration_s)
            return
        start = time.monotonic()
        self.advance(duration_s)
        if self.realtime:
            remaining = duration_s - (time.monotonic() - start)
            if remaining > 0:
                time.sleep(remaining)

    # ------------------------------------------------------------ background
    @property
    def running_in_background(self) -> bool:
        """Whether a background thread advances the world at wall rate."""
        return self._thread is not None and self._thread.is_alive()

    def start_background(self) -> None:
        """Starts a daemon thread that advances the world at wall rate."""
        if self.running_in_background:
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="SimClock", daemon=True)
        self._thread.start()

    def stop_background(self) -> None:
        """Stops the background thread (joins it)."""
        if self._thread is None:
            return
        self._stop.set()
        self._thread.join()
        self._thread = None

    def _run(self) -> None:
        last = time.monotonic()
        while not self._stop.wait(self.substep_s):
            now = time.monotonic()
            self.advance(now - last)
            last = now
