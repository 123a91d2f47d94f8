"""Progress a person can follow: a rich bar on a terminal, a line every few seconds when piped.

Collection and evaluation show a rich progress bar when stdout is a terminal; piped into
a file or run in CI, rich would print nothing until the end, so :func:`open_progress`
returns a :class:`LineProgress` instead, which prints one line per task every
``interval_s`` seconds and a last one when the work ends. Both take the same calls
(``add_task``, ``update``, used as a context manager).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from typing import Any, TextIO

__all__ = ["LineProgress", "open_progress"]

DEFAULT_INTERVAL_S = 10.0


@dataclass
class _Task:
    description: str
    total: float | None
    completed: float
    fields: dict[str, Any] = field(default_factory=dict)


class LineProgress:
    """The subset of ``rich.progress.Progress`` servonet uses, printed as plain lines.

    Args:
        interval_s: at most one line per task in this many seconds (wall time).
        stream: where lines go (default: stdout).
    """

    def __init__(self, interval_s: float = DEFAULT_INTERVAL_S, stream: TextIO | None = None):
        self.interval_s = float(interval_s)
        self.stream = stream or sys.stdout
        self._tasks: dict[int, _Task] = {}
        self._last: dict[int, float] = {}
        self._t0 = time.monotonic()

    def __enter__(self) -> LineProgress:
        self._t0 = time.monotonic()
        return self

    def __exit__(self, *exc: object) -> None:
        for task_id in self._tasks:
            self._print(task_id)

    def add_task(self, description: str, total: float | None = None, completed: float = 0, **fields: Any) -> int:
        """Registers a task; returns its id."""
        task_id = len(self._tasks)
        self._tasks[task_id] = _Task(description, total, completed, fields)
        self._last[task_id] = time.monotonic()
        return task_id

    def update(
        self,
        task_id: int,
        *,
        advance: float | None = None,
        completed: float | None = None,
        description: str | None = None,
        **fields: Any,
    ) -> None:
        """Updates a task; prints its line when ``interval_s`` has passed since its last one."""
        task = self._tasks[task_id]
        if completed is not None:
            task.completed = completed
        if advance is not None:
            task.completed += advance
        if description is not None:
            task.description = description
        task.fields.update(fields)
        if time.monotonic() - self._last[task_id] >= self.interval_s:
            self._print(task_id)

    def line(self, task_id: int) -> str:
        """The task's progress line: ``description: done/total (pct%) elapsed s, ETA s, fields``."""
        task = self._tasks[task_id]
        elapsed = time.monotonic() - self._t0
        text = f"{task.description}: {task.completed:g}"
        if task.total:
            frac = task.completed / task.total
            text += f"/{task.total:g} ({100 * frac:.0f}%)"
            eta = elapsed * (1 - frac) / frac if frac > 0 else None
            text += f" elapsed {elapsed:.0f} s" + ("" if eta is None else f", ETA {eta:.0f} s")
        else:
            text += f" elapsed {elapsed:.0f} s"
        extra = ", ".join(f"{k} {v}" for k, v in task.fields.items())
        return text + (f", {extra}" if extra else "")

    def _print(self, task_id: int) -> None:
        self._last[task_id] = time.monotonic()
        print(self.line(task_id), file=self.stream, flush=True)


def open_progress(*columns: Any, enabled: bool, interval_s: float = DEFAULT_INTERVAL_S) -> Any:
    """A rich ``Progress`` with ``columns`` on a terminal, a :class:`LineProgress` when piped.

    Args:
        columns: rich progress columns (terminal only).
        enabled: false = nothing is shown (a disabled rich ``Progress``).
        interval_s: the line period when piped, s.
    """
    from rich.progress import Progress

    if enabled and not sys.stdout.isatty():
        return LineProgress(interval_s)
    return Progress(*columns, disable=not enabled)
