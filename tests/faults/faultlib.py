"""Helpers of the fault-matrix tests (``tests/faults``): raw twin sockets, CLI runs, record checks."""

from __future__ import annotations

import socket
import time
from typing import Self

__all__ = ["TwinSocket"]


class TwinSocket:
    """A bare TCP client of the twin's control port that speaks bytes.

    Args:
        port: the control port on 127.0.0.1.
        timeout_s: connect and read timeout, s.
    """

    def __init__(self, port: int, timeout_s: float = 5.0):
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=timeout_s)
        self._pending = b""

    def send(self, data: bytes) -> None:
        """Sends raw bytes."""
        self.sock.sendall(data)

    def command(self, *commands: str) -> None:
        """Sends each command with its ``\\0`` terminator."""
        self.send(b"".join(c.encode("ascii") + b"\0" for c in commands))

    def wait_for(self, code: int, timeout_s: float = 5.0, refused: int | None = None) -> list[tuple[int, str]]:
        """Reads ``[code][data]`` messages until one with ``code`` (or ``refused``) arrives; returns all read.

        Raises:
            AssertionError: not within ``timeout_s``, the connection closed first, or a
                message is not ``[dddd][ascii text]``.
        """
        got: list[tuple[int, str]] = []
        deadline = time.monotonic() + timeout_s
        while True:
            while b"\0" in self._pending:
                raw, self._pending = self._pending.split(b"\0", 1)
                text = raw.decode("ascii")  # every reply is ASCII
                assert text.startswith("[") and text.endswith("]") and "][" in text, f"malformed reply {raw!r}"
                head, data = text[1:-1].split("][", 1)
                got.append((int(head), data))
                if got[-1][0] in (code, refused):
                    return got
            left = deadline - time.monotonic()
            assert left > 0, f"no [{code}] within {timeout_s} s; got {got}"
            self.sock.settimeout(left)
            chunk = self.sock.recv(65536)
            assert chunk, f"connection closed before [{code}]; got {got}"
            self._pending += chunk

    def close(self) -> None:
        """Closes the socket."""
        self.sock.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
