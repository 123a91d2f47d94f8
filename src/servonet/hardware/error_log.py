"""Which error put the Meca500 in error: its code and text, from mecademicpy's callback thread.

The robot reports an error state in its status and, in a separate message, the
code that caused it; a command sent while in error is answered with 1011
("already in error"), which is not a cause. :class:`RobotErrorLog` keeps the
first cause since the last reset, so the :class:`~servonet.errors.RobotError`
the adapter raises names it.
"""

from __future__ import annotations

import threading
from typing import Any

from servonet.errors import RobotError
from servonet.meca500_codes import Code

__all__ = ["RobotErrorLog"]


class RobotErrorLog:
    """The first error code and text since the last reset (thread-safe).

    Args:
        is_error: whether a status code is an error (mecademicpy's code table).
        wait_s: how long :meth:`error` waits for the message that accompanies an error status, s.
    """

    def __init__(self, is_error: Any, wait_s: float):
        self._is_error = is_error
        self._wait_s = wait_s
        self._lock = threading.Lock()
        self._seen = threading.Event()
        self._first: tuple[int, str] | None = None

    def on_message(self, message: Any) -> None:
        """Mecademicpy callback (its thread): remembers the message if it is the first cause."""
        code = int(message.id)
        if self._is_error(code) and code != Code.ALREADY_ERR:
            with self._lock:
                if self._first is None:
                    self._first = (code, str(message.data).rstrip("."))
                    self._seen.set()

    def clear(self) -> None:
        """Forgets the cause (after ResetError)."""
        with self._lock:
            self._first = None
            self._seen.clear()

    def error(self, what: str) -> RobotError:
        """The RobotError for a robot found in error during ``what``, with the cause's code."""
        self._seen.wait(self._wait_s)
        with self._lock:
            code, text = self._first if self._first else (None, "no error message received")
        return RobotError(
            f"Meca500 is in error during {what}: {text}. Call reset_error() (ResetError) once the cause is removed.",
            code=code,
        )
