"""Meca500 TCP text protocol: framing, parsing and the status codes the twin uses.

Facts from ``shared/meca500-protocol.md``, checked against mecademicpy 3.0.3's
source (``_robot_base.py``, ``mx_robot_def.py``): plain ASCII, every message ends
with ``\\0``; client -> robot ``Command(a,b,...)``, robot -> client ``[code][data]``;
from firmware 9.2 housekeeping commands come prefixed with ``-`` (silent).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Reply", "Code", "parse_command", "encode", "split_messages", "floats", "csv"]


class Code:
    """Meca500 status codes (``MxRobotStatusCode`` in mecademicpy)."""

    UNKNOWN_CMD = 1001
    ARG_ERR = 1003
    NOT_ACTIVATED = 1005
    NOT_HOMED = 1006
    JOINT_OVER_LIMIT = 1007
    ALREADY_ERR = 1011
    SINGULARITY_ERR = 1012
    OUT_OF_REACH = 1016
    MUST_BE_DEACTIVATED = 1026
    ACTIVATED = 2000
    ALREADY_ACTIVATED = 2001
    HOME_DONE = 2002
    HOME_ALREADY = 2003
    DEACTIVATED = 2004
    ERROR_RESET = 2005
    NO_ERROR_RESET = 2006
    STATUS_ROBOT = 2007
    GET_JOINTS = 2026
    GET_POSE = 2027
    PAUSE_MOTION = 2042
    RESUME_MOTION = 2043
    CLEAR_MOTION = 2044
    FW_VERSION_FULL = 2082
    GET_JOINT_LIMITS = 2090
    SET_JOINT_LIMITS = 2092
    SET_JOINT_LIMITS_CFG = 2093
    GET_JOINT_LIMITS_CFG = 2094
    ROBOT_SERIAL = 2083
    SYNC_CMD_QUEUE = 2097
    MONITORING_INTERVAL = 2116
    REAL_TIME_MONITORING = 2117
    RT_TARGET_JOINT_POS = 2200
    RT_TARGET_CART_POS = 2201
    RT_JOINT_POS = 2210
    RT_CART_POS = 2211
    RT_CART_VEL = 2214
    RT_CYCLE_END = 2230
    CONNECTED = 3000
    USER_ALREADY = 3001
    ERROR_MOTION = 3005
    CHECKPOINT_REACHED = 3030
    CHECKPOINT_DISCARDED = 3040


@dataclass(frozen=True)
class Reply:
    """One robot -> client message ``[code][data]``."""

    code: int
    data: str = ""


def encode(reply: Reply) -> bytes:
    """``[code][data]\\0`` in ASCII."""
    return f"[{reply.code}][{reply.data}]\0".encode("ascii")


def split_messages(buffer: str) -> tuple[list[str], str]:
    """Splits received text at ``\\0``: (complete messages, remainder)."""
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


def csv(values: object) -> str:
    """Comma-separated numbers with 6 decimals (the robot's own precision)."""
    return ",".join(f"{float(v):.6f}" for v in values)  # type: ignore[union-attr]
