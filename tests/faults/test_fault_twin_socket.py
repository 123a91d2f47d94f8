"""Fault rows of the protocol twin's control socket.

Bad bytes, huge lines, partial commands, connect/disconnect storms and a bounded-time fuzz:
the twin must answer or refuse, and keep serving.
"""

from __future__ import annotations

import logging
import os
import random
import socket
import time

import pytest
from faultlib import TwinSocket

from servonet.twin.protocol import MAX_MESSAGE_BYTES, MessageFramer

pytestmark = pytest.mark.timeout(120)

FUZZ_S = float(os.environ.get("SERVONET_FUZZ_S", "8"))  # wall seconds of fuzzing
SERIAL = "M500-TWIN-0001"


def _session(port: int, timeout_s: float = 2.0) -> TwinSocket:
    """A new control session, greeted [3000].

    A [3001] refusal is retried: the twin releases a session once its thread has read
    the previous client's disconnect, a moment after that socket closed.
    """
    t0 = time.monotonic()
    while True:
        c = TwinSocket(port, timeout_s)
        if c.wait_for(3000, timeout_s, refused=3001)[-1][0] == 3000:
            return c
        c.close()
        assert time.monotonic() - t0 < timeout_s, f"still refused [3001] after {timeout_s} s"
        time.sleep(0.01)


def _serves_a_new_client(port: int, timeout_s: float = 2.0) -> float:
    """Seconds until a new client is greeted and answered GetRobotSerial [2083]."""
    t0 = time.monotonic()
    with _session(port, timeout_s) as c:
        c.command("GetRobotSerial")
        assert c.wait_for(2083, timeout_s)[-1] == (2083, SERIAL)
    return time.monotonic() - t0


def test_framer_splits_bounds_and_resynchronizes():
    f = MessageFramer(max_bytes=8)
    assert f.feed(b"Get") == []
    assert f.feed(b"Pose\0Ho") == [b"GetPose"]
    assert f.feed(b"me\0\0") == [b"Home", b""]
    assert f.feed(b"x" * 5) == []
    assert f.feed(b"x" * 5) == [None]  # crossed the limit: reported once
    assert f.feed(b"x" * 10_000) == []  # dropped, not buffered
    assert len(f._buf) == 0
    assert f.feed(b"yy\0Home\0") == [b"Home"]  # the terminator ends the overlong message


def test_non_ascii_bytes_get_1001_and_the_twin_keeps_serving(start_twin):
    twin = start_twin()
    with TwinSocket(twin.server.port) as c:
        c.wait_for(3000)
        c.send(b"\xff\0")
        _, text = c.wait_for(1001)[-1]
        assert "non-ASCII" in text and "\\xff" in text
        c.command("GetRobotSerial")  # the same session still works
        assert c.wait_for(2083)[-1] == (2083, SERIAL)
    assert _serves_a_new_client(twin.server.port) < 2.0  # the slot was released


def test_huge_unterminated_line_gets_1002_in_bounded_time_and_memory(start_twin):
    twin = start_twin()
    with TwinSocket(twin.server.port, timeout_s=10) as c:
        c.wait_for(3000)
        t0 = time.monotonic()
        c.send(b"A" * 10_000_000)  # 10 MB, no terminator
        c.wait_for(1002, 5.0)
        c.send(b"\0")
        c.command("GetRobotSerial")  # framing resumes after the overlong message's terminator
        assert c.wait_for(2083, 5.0)[-1] == (2083, SERIAL)
        handled_s = time.monotonic() - t0
    assert handled_s < 5.0
    assert _serves_a_new_client(twin.server.port) < 2.0


def test_partial_command_then_disconnect_releases_the_slot(start_twin):
    twin = start_twin()
    with TwinSocket(twin.server.port) as c:
        c.wait_for(3000)
        c.command("ActivateRobot", "Home")
        c.wait_for(2002)
        c.send(b"MoveJointsVel(90,0,0")  # never finished
    assert _serves_a_new_client(twin.server.port) < 2.0
    assert not any(twin.rig.robot.joint_vel_deg_s())  # the half command never moved the arm


def _fuzz_message(rng: random.Random) -> bytes:
    """One fuzz input: random bytes, a mutated real command, a partial command or a huge line."""
    kind = rng.random()
    if kind < 0.3:
        return bytes(rng.randrange(256) for _ in range(rng.randrange(1, 300)))
    if kind < 0.7:
        names = ["MoveJointsVel", "MovePose", "MoveLin", "MoveJoints", "SetVelTimeout", "SetJointVelLimit",
                 "SetCartLinVel", "SetCheckpoint", "SyncCmdQueue", "GetRtJointPos", "GetRtCartPos", "ActivateRobot",
                 "Home", "ResumeMotion", "PauseMotion", "ClearMotion", "ResetError", "SetMonitoringInterval",
                 "SetCtrlPortMonitoring", "GetStatusRobot", "Bogus"]  # fmt: skip
        values = ["0", "-1", "1e308", "-1e308", "nan", "inf", "-inf", "", "abc", "1,2", "((", ")", "1e-320", "  7 "]
        args = ",".join(rng.choice([*values, f"{rng.uniform(-1e3, 1e3):.3f}"]) for _ in range(rng.randrange(8)))
        return f"{rng.choice(['', '-'])}{rng.choice(names)}({args})".encode() + b"\0"
    if kind < 0.9:
        return b"MovePose(255,0,1"[: rng.randrange(1, 16)]  # partial, never terminated
    return b"Z" * rng.randrange(MAX_MESSAGE_BYTES, 3 * MAX_MESSAGE_BYTES) + rng.choice([b"", b"\0"])


def test_fuzz_the_control_socket_for_a_bounded_time(start_twin, caplog):
    """Random inputs and connect/disconnect storms for FUZZ_S s; after each round a new client is served."""
    twin = start_twin()
    port = twin.server.port
    rng = random.Random(1303)
    caplog.set_level(logging.ERROR, logger="servonet.twin")
    counts = {"rounds": 0, "messages": 0, "bytes": 0, "storm_connections": 0, "replies": 0}
    deadline = time.monotonic() + FUZZ_S
    while time.monotonic() < deadline:
        if rng.random() < 0.2:  # storm: connect and drop at once, some mid-command
            for _ in range(rng.randrange(5, 30)):
                s = socket.create_connection(("127.0.0.1", port), timeout=2)
                if rng.random() < 0.5:
                    s.sendall(b"GetRobotSer")
                s.close()
                counts["storm_connections"] += 1
        else:
            with _session(port) as c:
                for _ in range(rng.randrange(1, 20)):
                    data = _fuzz_message(rng)
                    c.send(data)
                    counts["messages"] += 1
                    counts["bytes"] += len(data)
                c.send(b"\0")  # end whatever is partial
                c.command("SyncCmdQueue(4242)")  # every reply before it is well formed ASCII
                counts["replies"] += len(c.wait_for(2097, 5.0))
        counts["rounds"] += 1
        assert _serves_a_new_client(port) < 2.0, counts
    print(f"twin fuzz: {FUZZ_S:.0f} s, {counts}")
    assert counts["rounds"] > 10
    assert not [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR]  # no twin bug was hit
