"""Helpers of the fault-matrix tests (``tests/faults``): raw twin sockets, CLI runs, record checks."""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Self

import numpy as np
import pandas as pd

import servonet.errors
from servonet.kinematics import MECA500

__all__ = ["TwinSocket", "assert_one_line_error", "assert_record_safe", "cli", "run_cli", "servo_overrides"]

BIN = Path(sys.executable).parent
_ERROR_LINE = re.compile(r"^(servonet-[a-z]+): ([A-Za-z]+): (.+)$")


def servo_overrides(policies: Any, out: Path) -> list[str]:
    """``servonet-servo`` overrides for a quick sim run: the two policies, no MLflow, no scene video."""
    return [
        f"policy.coarse={policies.coarse}",
        f"policy.refine={policies.refine}",
        "record.mlflow=false",
        "record.scene_video=false",
        f"out={out}",
    ]


def cli(app: str, *args: str, tmp_path: Path, **popen) -> subprocess.Popen:
    """Starts ``servonet-<app> *args`` (Hydra's run dir under ``tmp_path``, SIGINT deliverable).

    A background shell starts pytest with SIGINT ignored, which a child inherits through exec
    (a handler does not: it resets to the default). The disposition is changed only around the
    fork, so this process's (and every later test's) SIGINT handling stays what it was.
    """
    previous = signal.getsignal(signal.SIGINT)
    if previous == signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return subprocess.Popen(
            [str(BIN / f"servonet-{app}"), *args, f"hydra.run.dir={tmp_path / 'hydra' / app}"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env={**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")},
            **popen,
        )
    finally:
        if previous == signal.SIG_IGN:
            signal.signal(signal.SIGINT, signal.SIG_IGN)


def run_cli(app: str, *args: str, tmp_path: Path, timeout_s: float = 300) -> subprocess.CompletedProcess:
    """Runs ``servonet-<app> *args`` to the end; returns its exit code and output."""
    proc = cli(app, *args, tmp_path=tmp_path)
    out, err = proc.communicate(timeout=timeout_s)
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def assert_one_line_error(res: subprocess.CompletedProcess, error: str, fragment: str) -> str:
    """The run ended on one ``servonet-<app>: <error>: <message>`` line with ``error``'s exit code.

    Returns:
        The message.
    """
    assert "Traceback" not in res.stderr, res.stderr[-3000:]
    lines = res.stderr.strip().splitlines()
    assert lines, f"no error line; stdout: {res.stdout[-2000:]}"
    errors = [m for m in map(_ERROR_LINE.match, lines) if m]
    assert len(errors) == 1, res.stderr[-3000:]
    _, name, message = errors[0].groups()
    assert name == error and fragment in message, errors[0].group(0)
    assert res.returncode == getattr(servonet.errors, name).exit_code, (res.returncode, errors[0].group(0))
    return message


def assert_record_safe(out: Path, stop_reason: str) -> pd.DataFrame:
    """A servo record in ``out``: table, summary, the stop it ended with, and no speed limit exceeded.

    Returns:
        The step table.
    """
    import json

    summary = json.loads((out / "summary.json").read_text())
    assert summary["stop_reason"] == stop_reason, summary
    steps = pd.read_csv(out / "steps.csv")
    assert len(steps) == summary["steps"] >= 1
    cmd = steps[[f"qdot_cmd{j}" for j in range(1, 7)]].to_numpy()
    assert not np.any(cmd[-1]), f"last recorded command {cmd[-1]} is not the stop"
    assert np.all(np.abs(cmd) <= MECA500.joint_speed_limits_deg_s + 1e-9)  # Table 3.1, every row
    assert steps["speed_ratio_cmd"].max() <= 1.0 + 1e-9
    return steps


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
        r"""Sends each command with its ``\0`` terminator."""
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
