"""TCP servers of the protocol twin: control port, monitoring port, cyclic stream.

What the unmodified mecademicpy 3.0.3 client needs (read from its source):

- on connect the robot greets with ``[3000][Connected to Meca500 R3 vX.Y.Z]``; the
  version sets the client's feature flags;
- the client then asks ``GetRobotSerial`` [2083], ``GetFwVersionFull`` [2082],
  ``GetRealTimeMonitoring`` [2117], ``GetMonitoringInterval`` [2116], sends
  ``SetRtc`` (no reply) and, from 9.0, ``SetCtrlPortMonitoring(1)`` awaiting a
  status [2007]; before 9.0 it asks ``GetStatusRobot`` and opens the monitoring
  port (10001), where the cyclic data flows;
- the cyclic stream is mandatory: 10 s of silence and the client declares the
  robot gone. Each cycle sends joints [2210], pose [2211], cart velocity [2214],
  targets [2200]/[2201] and end of cycle [2230], all with one timestamp (µs);
- synchronous gets send ``SyncCmdQueue(n)`` first: ``[2097][n]`` precedes the data;
- status [2007] is never polled: it is pushed on every change.

One control client at a time (a second one gets [3001] and is closed, as on the
robot); when it disconnects, the motion pauses and its motion queue stays (as the
controller may keep it): the next client must ClearMotion before ResumeMotion.
Whatever a client sends it gets an answer (:func:`~servonet.twin.protocol.decode`)
or is refused, and a session releases the control slot on every path.

Longer than 300 lines because the accept, control, monitoring and cycle loops and the
command table share the world lock and the one control slot: apart, each would reach
into the others' state.
"""

from __future__ import annotations

import contextlib
import logging
import socket
import threading
import time
from collections.abc import Callable

from servonet.devices import SETTING_RANGES
from servonet.errors import ConfigError
from servonet.meca500_codes import Code
from servonet.sim import SimRobot
from servonet.twin.arm import ArmDefaults, TwinArm
from servonet.twin.protocol import MessageFramer, Reply, csv, decode, floats
from servonet.twin.session import Session, parse_version

__all__ = ["TwinServer"]

log = logging.getLogger(__name__)

_RECV_BYTES = 4096
_SOCKET_TIMEOUT_S = 1.0  # a client that stops reading for this long is dropped (sends hold the world lock)
_RT_CODES = "2200,2201,2210,2211,2214,2230"
_BACKLOG = 64  # pending connections the kernel queues: a connect storm must not wait for SYN retries (1 s)


class TwinServer:
    """Serves one :class:`~servonet.sim.SimRobot` behind the Meca500 protocol.

    The robot's world must be advanced by its clock elsewhere (:func:`servonet.twin.open_twin` does);
    this server holds ``lock`` (the world lock) for every command and every cycle.

    Args:
        robot: the simulated arm.
        lock: the world lock shared with the clock thread.
        host: listen address.
        port: control port (0 picks a free one; see :attr:`port`).
        monitor_port: monitoring port, used for firmware < 9 only.
        firmware_version: advertised ``X.Y.Z``.
        serial: advertised serial number.
        monitoring_interval_s: period of the cyclic stream, s.
    """

    def __init__(
        self,
        robot: SimRobot,
        lock: threading.RLock,
        *,
        host: str,
        port: int,
        monitor_port: int,
        firmware_version: str,
        serial: str,
        monitoring_interval_s: float,
    ):
        self.version = parse_version(firmware_version)
        if self.version >= (11, 1, 5):
            raise ConfigError(
                f"twin firmware_version={firmware_version}: mecademicpy switches to "
                "its JSON API from 11.1.5, which the twin does not speak; use <= 11.1.4"
            )
        self._version_text = firmware_version.strip()
        self._serial = serial
        self._interval_s = float(monitoring_interval_s)
        self._lock = lock
        self._robot = robot
        self.arm = TwinArm(robot, ArmDefaults(), discards_checkpoints=self.version >= (10, 2, 1))
        self._t0 = time.monotonic()
        self._last_t_us = 0
        self._stop = threading.Event()
        self._control: Session | None = None
        self._monitors: list[Session] = []
        self._threads: list[threading.Thread] = []
        self._listeners: list[socket.socket] = []
        self.host = host
        self.port = self._listen(host, port, "control")
        self.monitor_port = self._listen(host, monitor_port, "monitor") if self.version < (9, 0, 0) else None

    # ----------------------------------------------------------- lifecycle
    def _listen(self, host: str, port: int, kind: str) -> int:
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind((host, port))
        except OSError as e:
            sock.close()
            self.close()
            raise ConfigError(
                f"twin {kind} port {host}:{port} is not free ({e}); pick another "
                f"{'port' if kind == 'control' else 'monitor_port'}="
            ) from e
        sock.listen(_BACKLOG)
        self._listeners.append(sock)
        self._spawn(self._accept_loop, sock, kind)
        return sock.getsockname()[1]

    def start(self) -> None:
        """Starts the cyclic real-time stream (the listeners already accept)."""
        self._spawn(self._cycle_loop)

    def close(self) -> None:
        """Closes every socket and joins the threads; safe to call twice."""
        self._stop.set()
        for sock in self._listeners:
            with contextlib.suppress(OSError):
                sock.shutdown(socket.SHUT_RDWR)
            sock.close()
        for session in [self._control, *self._monitors]:
            if session is not None:
                session.close()
        for t in self._threads:
            if t is not threading.current_thread():
                t.join(timeout=2.0)

    @property
    def monitoring_clients(self) -> int:
        """How many clients are connected to the monitoring port."""
        return sum(1 for m in self._monitors if m.alive)

    @property
    def control_connected(self) -> bool:
        """Whether a control client is connected."""
        return self._control is not None and self._control.alive

    def drop_connections(self) -> None:
        """Closes the client sockets (fault injection: a pulled cable); listeners stay."""
        for session in [self._control, *self._monitors]:
            if session is not None:
                session.close()

    def _spawn(self, target: Callable[..., object], *args: object) -> None:
        t = threading.Thread(target=target, args=args, name=f"twin-{target.__name__}", daemon=True)
        self._threads = [old for old in self._threads if old.is_alive()]  # sessions come and go
        self._threads.append(t)
        t.start()

    # ----------------------------------------------------------- sockets
    def _accept_loop(self, listener: socket.socket, kind: str) -> None:
        while not self._stop.is_set():
            try:
                sock, _ = listener.accept()
            except OSError:
                return
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            sock.settimeout(_SOCKET_TIMEOUT_S)
            session = Session(sock, kind)
            if kind == "control":
                if self._control is not None and self._control.alive:
                    session.send([Reply(Code.USER_ALREADY, "Another user is already connected, closing connection.")])
                    session.close()
                    continue
                self._control = session
                session.send([Reply(Code.CONNECTED, f"Connected to Meca500 R3 v{self._version_text}")])
                self._spawn(self._control_loop, session)
            else:
                session.send([Reply(Code.CONNECTED, f"Connected to Meca500 R3 v{self._version_text}")])
                self._monitors.append(session)
                self._spawn(self._drain_loop, session)

    def _drain_loop(self, session: Session) -> None:
        """Monitoring sockets carry no commands: read until the client leaves."""
        while session.alive:
            try:
                if not session.sock.recv(_RECV_BYTES):
                    break
            except TimeoutError:
                continue
            except OSError:
                break
        session.close()
        if session in self._monitors:
            self._monitors.remove(session)

    def _control_loop(self, session: Session) -> None:
        """Serves one control client; whatever it sends or however it leaves, its slot is released."""
        framer = MessageFramer()
        try:
            while session.alive and not self._stop.is_set():
                try:
                    data = session.sock.recv(_RECV_BYTES)
                except TimeoutError:
                    continue
                except OSError:
                    break
                if not data:
                    break
                for raw in framer.feed(data):
                    self._answer(session, raw)
        except Exception:  # a twin bug must not keep the slot taken: log, drop this client
            log.exception("twin: control session failed; closing it")
        finally:
            session.close()
            with self._lock:
                if self._control is session:
                    self._control = None
                    if not self._stop.is_set():
                        log.info("twin: control client disconnected; motion paused")
                        self.arm.connection_lost()

    def _answer(self, session: Session, raw: bytes | None) -> None:
        """Answers one framed message (``None``: one longer than MAX_MESSAGE_BYTES).

        Replies go out under the world lock, so they and the cycle's events keep their order.
        """
        command = decode(raw)
        if isinstance(command, Reply):
            session.send([command])
            return
        name, args = command
        if not name:
            return
        with self._lock:
            try:
                replies = self._handle(session, name, args)
            except Exception:  # answer and keep serving; the log keeps the trace
                log.exception("twin: command %.80r failed", raw)
                replies = [Reply(Code.ARG_ERR, f"Argument error: {name[:40]} could not be executed.")]
            session.send(replies + self.arm.drain())

    # ----------------------------------------------------------- commands
    def _t_us(self) -> int:
        t = max(self._last_t_us, int((time.monotonic() - self._t0) * 1e6))
        self._last_t_us = t
        return t

    def _handle(self, session: Session, name: str, args: list[str]) -> list[Reply]:
        v = self._version_text
        if name == "GetRobotSerial":
            return [Reply(Code.ROBOT_SERIAL, self._serial)]
        if name == "GetFwVersionFull":
            return [Reply(Code.FW_VERSION_FULL, f"{v}.0-twin")]
        if name in ("GetRealTimeMonitoring", "SetRealTimeMonitoring"):
            return [Reply(Code.REAL_TIME_MONITORING, _RT_CODES)]
        if name == "GetMonitoringInterval":
            return [Reply(Code.MONITORING_INTERVAL, f"{self._interval_s:.6f}")]
        if name in ("SetRtc", "LogTrace"):
            return []
        if name == "SetMonitoringInterval":
            vals = floats(args, 1)
            lo, hi = SETTING_RANGES["SetMonitoringInterval"]
            if vals is None or not lo <= vals[0] <= hi:
                return [Reply(Code.ARG_ERR, f"Argument error: SetMonitoringInterval({','.join(args)}).")]
            self._interval_s = vals[0]
            return []
        if name == "SetCtrlPortMonitoring":
            session.rt_enabled = bool(args) and args[0].strip() not in ("0", "")
            return [self.arm.status()]
        if name == "GetStatusRobot":
            return [self.arm.status()]
        if name == "SyncCmdQueue":
            return [Reply(Code.SYNC_CMD_QUEUE, args[0] if args else "0")]
        rt = {
            "GetRtJointPos": Code.RT_JOINT_POS,
            "GetRtCartPos": Code.RT_CART_POS,
            "GetRtCartVel": Code.RT_CART_VEL,
            "GetRtTargetJointPos": Code.RT_TARGET_JOINT_POS,
            "GetRtTargetCartPos": Code.RT_TARGET_CART_POS,
        }
        if name in rt:
            return [r for r in self.arm.rt_messages(self._t_us()) if r.code == rt[name]]
        if name == "GetJoints":
            return [Reply(Code.GET_JOINTS, csv(self._robot.joints_deg()))]
        if name == "GetPose":
            return [Reply(Code.GET_POSE, csv(self._robot.pose()))]
        return self.arm.command(name, args)

    # ----------------------------------------------------------- cycle
    def _cycle_loop(self) -> None:
        next_t = time.monotonic()
        while not self._stop.is_set():
            with self._lock:
                self.arm.advance()
                events = self.arm.drain()
                rt = self.arm.rt_messages(self._t_us())
                control = self._control
                if control is not None and control.alive:
                    control.send(events + (rt if control.rt_enabled else []))
                for monitor in list(self._monitors):
                    monitor.send(rt)
            next_t += self._interval_s
            delay = next_t - time.monotonic()
            if delay < -self._interval_s:  # fell behind (loaded machine): don't burst
                next_t = time.monotonic()
            self._stop.wait(max(0.0, delay))
