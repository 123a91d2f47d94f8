"""One accepted socket of the twin, and the firmware version the twin claims.

A :class:`Session` is written to from several threads (replies, status pushes,
the cyclic stream) and closes once; a send that fails closes it.
"""

from __future__ import annotations

import contextlib
import socket
import threading
from collections.abc import Iterable

from servonet.errors import ConfigError
from servonet.twin.protocol import Reply, encode

__all__ = ["Session", "parse_version"]


def parse_version(text: str) -> tuple[int, int, int]:
    """``"9.3.0"`` -> ``(9, 3, 0)``; ConfigError for anything else."""
    try:
        major, minor, patch = (int(p) for p in text.strip().split(".")[:3])
    except ValueError as e:
        raise ConfigError(f"twin firmware_version={text!r}: expected X.Y.Z, e.g. 9.3.0 or 8.4.4") from e
    return major, minor, patch


class Session:
    """One accepted socket: thread-safe sends, closes once."""

    def __init__(self, sock: socket.socket, kind: str):
        self.sock = sock
        self.kind = kind
        self.rt_enabled = kind == "monitor"
        self.alive = True
        self._send_lock = threading.Lock()

    def send(self, replies: Iterable[Reply]) -> None:
        """Sends the replies in one write; a failed write closes the session."""
        data = b"".join(encode(r) for r in replies)
        if not data or not self.alive:
            return
        with self._send_lock:
            try:
                self.sock.sendall(data)
            except OSError:
                self.close()

    def close(self) -> None:
        """Shuts the socket down; safe to call twice."""
        self.alive = False
        with contextlib.suppress(OSError):
            self.sock.shutdown(socket.SHUT_RDWR)
        self.sock.close()
