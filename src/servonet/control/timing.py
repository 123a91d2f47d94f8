"""Per-section timing of the loop: p50/p99 and overruns, in ms."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

__all__ = ["SECTIONS", "SectionTimer", "period_stats"]

SECTIONS = ("capture", "inference", "kinematics", "command")
"""Sections of one tick: device reads, network, inverse + safety + EMA, command send."""


class SectionTimer:
    """Collects wall-clock durations per section and per tick.

    Args:
        period_s: loop period; a tick whose compute time exceeds it is an overrun.
    """

    def __init__(self, period_s: float):
        self.period_s = period_s
        self.samples: dict[str, list[float]] = {s: [] for s in SECTIONS}
        self.ticks: list[float] = []
        self._current: dict[str, float] = {}

    @contextmanager
    def section(self, name: str) -> Iterator[None]:
        """Times the enclosed block into section ``name`` of the current tick."""
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self._current[name] = self._current.get(name, 0.0) + time.perf_counter() - t0

    def end_tick(self) -> dict[str, float]:
        """Closes the tick; returns its section times in ms (missing sections 0)."""
        row = {s: self._current.get(s, 0.0) for s in SECTIONS}
        for s in SECTIONS:
            self.samples[s].append(row[s])
        self.ticks.append(sum(row.values()))
        self._current = {}
        return {f"{k}_ms": v * 1e3 for k, v in row.items()}

    def report(self) -> dict:
        """``{section: {p50_ms, p99_ms, max_ms}, total: {...}, overruns, ticks, period_ms}``."""

        def stats(values: list[float]) -> dict[str, float]:
            if not values:
                return {"p50_ms": float("nan"), "p99_ms": float("nan"), "max_ms": float("nan")}
            a = np.asarray(values) * 1e3
            return {
                "p50_ms": float(np.percentile(a, 50)),
                "p99_ms": float(np.percentile(a, 99)),
                "max_ms": float(a.max()),
            }

        out: dict[str, object] = {s: stats(self.samples[s]) for s in SECTIONS}
        out["total"] = stats(self.ticks)
        out["overruns"] = int(sum(t > self.period_s for t in self.ticks))
        out["ticks"] = len(self.ticks)
        out["period_ms"] = self.period_s * 1e3
        return out


def period_stats(tick_times_s: list[float], period_s: float) -> dict[str, float]:
    """The loop's measured period from its tick start times on the rig's clock.

    Args:
        tick_times_s: start time of every tick, s.
        period_s: the configured period (``control.dt_s``), s.

    Returns:
        ``{target_ms, median_ms, p95_ms, max_ms}`` (NaN with fewer than two ticks).
    """
    periods_ms = np.diff(np.asarray(tick_times_s, dtype=float)) * 1e3
    if periods_ms.size == 0:
        nan = float("nan")
        return {"target_ms": period_s * 1e3, "median_ms": nan, "p95_ms": nan, "max_ms": nan}
    return {
        "target_ms": period_s * 1e3,
        "median_ms": float(np.median(periods_ms)),
        "p95_ms": float(np.percentile(periods_ms, 95)),
        "max_ms": float(periods_ms.max()),
    }
