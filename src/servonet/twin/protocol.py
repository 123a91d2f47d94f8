r"""Meca500 TCP text protocol: framing and parsing (the codes are :class:`servonet.meca500_codes.Code`).

Facts read from mecademicpy 3.0.3's source (``_robot_base.py``,
``mx_robot_def.py``) and tried against a loopback server: plain ASCII, every message ends
with ``\0``; client -> robot ``Command(a,b,...)``, robot -> client ``[code][data]``;
from firmware 9.2 housekeeping commands come prefixed with ``-`` (silent).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from servonet.meca500_codes import Code

__all__ = ["MAX_MESSAGE_BYTES", "MessageFramer", "Reply", "csv", "decode", "encode", "floats", "parse_command"]

MAX_MESSAGE_BYTES = 4096
"""Longest client message the twin accepts, terminator excluded (a MoveJointsVel is ~100 bytes)."""


@dataclass(frozen=True)
class Reply:
    """One robot -> client message ``[code][data]``."""

    code: int
    data: str = ""


def encode(reply: Reply) -> bytes:
    r"""``[code][data]\0`` in ASCII (anything else in ``data`` is backslash-escaped, never an error)."""
    return f"[{reply.code}][{reply.data}]\0".encode("ascii", errors="backslashreplace")


class MessageFramer:
    r"""Splits a received byte stream at ``\0`` into messages, in bounded memory.

    A message longer than ``max_bytes`` is reported once, as ``None``, when it crosses
    the limit; its bytes are dropped up to its terminator, and framing resumes after it.

    Args:
        max_bytes: longest message kept, terminator excluded.
    """

    def __init__(self, max_bytes: int = MAX_MESSAGE_BYTES):
        self.max_bytes = max_bytes
        self._buf = bytearray()
        self._discarding = False

    def feed(self, data: bytes) -> list[bytes | None]:
        """The messages completed by ``data`` (bytes, terminator stripped), ``None`` for an overlong one."""
        out: list[bytes | None] = []
        start = 0
        while True:
            end = data.find(b"\0", start)
            if not self._discarding:
                self._buf += data[start:] if end < 0 else data[start:end]
                if len(self._buf) > self.max_bytes:
                    out.append(None)
                    self._buf.clear()
                    self._discarding = True
            if end < 0:
                return out
            if not self._discarding:
                out.append(bytes(self._buf))
            self._buf.clear()
            self._discarding = False
            start = end + 1


def parse_command(text: str) -> tuple[str, list[str]]:
    """``"-SetCheckpoint(8001)"`` -> ``("SetCheckpoint", ["8001"])``; empty name for keep-alives."""
    text = text.strip().lstrip("-").strip()
    if "(" not in text:
        return text, []
    name, rest = text.split("(", 1)
    body = rest.rsplit(")", 1)[0].strip()
    return name.strip(), ([a.strip() for a in body.split(",")] if body else [])


def decode(raw: bytes | None) -> tuple[str, list[str]] | Reply:
    """One framed message as ``(name, args)``, or the error reply the robot gives to it.

    Args:
        raw: a message from :meth:`MessageFramer.feed` (``None``: one past ``MAX_MESSAGE_BYTES``).

    Returns:
        The parsed command (empty name: a keep-alive), or [1002] for an overlong message and
        [1001] for non-ASCII bytes: the session goes on after either.
    """
    if raw is None:
        return Reply(Code.SYNTAX_ERR, f"Syntax error: command longer than {MAX_MESSAGE_BYTES} bytes.")
    try:
        text = raw.decode("ascii")
    except UnicodeDecodeError:
        return Reply(Code.UNKNOWN_CMD, f"Unknown command: non-ASCII bytes {raw[:40]!r}.")
    return parse_command(text)


def floats(args: list[str], n: int | tuple[int, ...]) -> list[float] | None:
    """The arguments as finite floats when their count is ``n`` (or one of ``n``) and all parse; else None."""
    counts = (n,) if isinstance(n, int) else n
    if len(args) not in counts:
        return None
    try:
        values = [float(a) for a in args]
    except ValueError:
        return None
    return values if all(math.isfinite(v) for v in values) else None


def csv(values: Iterable[float]) -> str:
    """Comma-separated numbers with 6 decimals (the robot's own precision)."""
    return ",".join(f"{float(v):.6f}" for v in values)
