r"""Meca500 TCP text protocol: framing and parsing (the codes are :class:`servonet.meca500_codes.Code`).

Facts read from mecademicpy 3.0.3's source (``_robot_base.py``,
``mx_robot_def.py``) and tried against a loopback server: plain ASCII, every message ends
with ``\0``; client -> robot ``Command(a,b,...)``, robot -> client ``[code][data]``;
from firmware 9.2 housekeeping commands come prefixed with ``-`` (silent).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

__all__ = ["Reply", "parse_command", "encode", "split_messages", "floats", "csv"]


@dataclass(frozen=True)
class Reply:
    """One robot -> client message ``[code][data]``."""

    code: int
    data: str = ""


def encode(reply: Reply) -> bytes:
    r"""``[code][data]\0`` in ASCII."""
    return f"[{reply.code}][{reply.data}]\0".encode("ascii")


def split_messages(buffer: str) -> tuple[list[str], str]:
    r"""Splits received text at ``\0``: (complete messages, remainder)."""
    parts = buffer.split("\0")
    return parts[:-1], parts[-1]


def parse_command(text: str) -> tuple[str, list[str]]:
    """``"-SetCheckpoint(8001)"`` -> ``("SetCheckpoint", ["8001"])``; empty name for keep-alives."""
    text = text.strip().lstrip("-").strip()
    if "(" not in text:
        return text, []
    name, rest = text.split("(", 1)
    body = rest.rsplit(")", 1)[0].strip()
    return name.strip(), ([a.strip() for a in body.split(",")] if body else [])


def floats(args: list[str], n: int | tuple[int, ...]) -> list[float] | None:
    """The arguments as floats when their count is ``n`` (or one of ``n``) and all parse; else None."""
    counts = (n,) if isinstance(n, int) else n
    if len(args) not in counts:
        return None
    try:
        return [float(a) for a in args]
    except ValueError:
        return None


def csv(values: Iterable[float]) -> str:
    """Comma-separated numbers with 6 decimals (the robot's own precision)."""
    return ",".join(f"{float(v):.6f}" for v in values)
