"""The Meca500 through the official client, mecademicpy, as a :class:`servonet.devices.Robot`.

The adapter connects in mecademicpy's asynchronous mode (commands return once
sent; the robot answers on its own time) with ``disconnect_on_exception=False``,
so that this module, not the client, decides what happens after a failure:

- connecting clears the motion queue before resuming: moves a previous client left
  queued (the controller keeps them when a link drops) never run;
- every exit path (``close``, leaving the ``with`` block, ``atexit``) sends zero
  joint velocity and ``PauseMotion``, then disconnects; a SIGINT handler sends the
  same two commands at once before the interrupt propagates. All idempotent.
- ``close`` puts back exactly the SIGINT handler it found (Python's default, a function,
  ``SIG_DFL``, ``SIG_IGN``). After the halt, SIGINT goes on to a previous Python function,
  else raises ``KeyboardInterrupt``, even where SIGINT was ignored (a background job): a
  paused arm under a program that carries on would be a silent stall. A handler installed
  outside Python (``getsignal`` gives ``None``) cannot be put back: it is left in place.
- the robot's error state becomes :class:`servonet.errors.RobotError` with the
  Meca500 code the robot sent (1016 out of reach, 1007 joint over limit, ...);
- every mecademicpy exception is wrapped in :class:`~servonet.errors.HardwareError`
  (or ``RobotError`` when the robot is in error) with the original as ``__cause__``.

Units are the Meca500's: deg, deg/s, mm, mm/s; poses ``[x, y, z, alpha, beta, gamma]``.

Longer than 300 lines because it is one adapter: every method of the Robot
protocol maps to mecademicpy calls, and every exit path (close, atexit, SIGINT)
must sit with the connection it stops. Which error put the robot in error is
:mod:`servonet.hardware.error_log`'s.
"""

from __future__ import annotations

import atexit
import logging
import signal
import threading
from collections.abc import Callable
from typing import Any

import numpy as np

from servonet.devices import SETTING_RANGES
from servonet.errors import HardwareError
from servonet.hardware.config import Meca500Config
from servonet.hardware.error_log import RobotErrorLog
from servonet.hardware.sdk import missing_sdk
from servonet.meca500_codes import Code

try:
    import mecademicpy.robot as mdr
    import mecademicpy.robot_classes as mdc
    from mecademicpy.mx_robot_def import robot_status_code_info
except ImportError as exc:
    raise missing_sdk("mecademicpy", "robot=meca500") from exc

__all__ = ["Meca500Robot"]

log = logging.getLogger(__name__)

_N_JOINTS = 6
_ERROR_CODE_WAIT_S = 0.5  # how long to wait for the error message that accompanies an error status


def _is_error_code(code: int) -> bool:
    info = robot_status_code_info.get(code)
    return info is not None and bool(info.is_error)


class Meca500Robot:
    """A Meca500 arm over TCP (mecademicpy), implementing :class:`servonet.devices.Robot`.

    Connects in the constructor; use as a context manager (or call :meth:`close`).

    Args:
        cfg: the ``robot=meca500`` config node.
        client: a mecademicpy ``Robot`` to use (tests); a new one by default.
    """

    def __init__(self, cfg: Meca500Config, client: mdr.Robot | None = None):
        self._cfg = cfg
        self._robot = client if client is not None else mdr.Robot()
        self._lock = threading.RLock()
        self._closed = False
        self._errors = RobotErrorLog(_is_error_code, _ERROR_CODE_WAIT_S)
        self._prev_sigint: Callable[[int, Any], Any] | int | None = None  # a handler as signal.getsignal gives it
        self._sigint_installed = False
        callbacks = mdc.RobotCallbacks()
        callbacks.on_command_message = self._errors.on_message
        callbacks.on_monitor_message = self._errors.on_message
        self._robot.RegisterCallbacks(callbacks, run_callbacks_in_separate_thread=True)
        try:
            self._robot.Connect(
                address=cfg.address,
                enable_synchronous_mode=False,
                disconnect_on_exception=False,
                timeout=cfg.connect_timeout_s,
            )
        except mdc.MecademicException as e:
            raise HardwareError(
                f"cannot connect to the Meca500 at robot.address={cfg.address!r}: {e}. "
                "Check the cable/IP (or that servonet-twin runs on that port)."
            ) from e
        info = self._robot.GetRobotInfo()
        self.firmware_version = str(info.version)
        self._supports_joint_vel_limit = bool(info.supports_joint_vel_limit)
        log.info("connected to %s", info)
        if not cfg.synchronous_reads:  # the cached cart velocity is optional cyclic data: enable it
            self._call("SetRealTimeMonitoring", lambda r: r.SetRealTimeMonitoring(Code.RT_CART_VEL))
        atexit.register(self.close)
        if cfg.handle_sigint and threading.current_thread() is threading.main_thread():
            self._install_sigint_handler()

    # ------------------------------------------------------------------ context
    def __enter__(self) -> Meca500Robot:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---------------------------------------------------------------- protocol
    def activate_and_home(self) -> None:
        """Activates and homes (no-op when already homed), then applies the config's settings.

        The velocity timeout, joint speed limit and linear speed are sent again each
        time: the robot restores its defaults at every activation.
        """
        status = self._call(
            "GetStatusRobot", lambda r: r.GetStatusRobot(synchronous_update=True, timeout=self._cfg.command_timeout_s)
        )
        if status.error_status:
            self._raise_robot_error("activate_and_home")
        if not (status.activation_state and status.homing_state):
            self._call("ActivateAndHome", lambda r: r.ActivateAndHome())
            self._call("WaitActivated", lambda r: r.WaitActivated(timeout=self._cfg.activate_timeout_s))
            self._call("WaitHomed", lambda r: r.WaitHomed(timeout=self._cfg.home_timeout_s))
        # A dropped connection leaves the motion paused with the previous client's queue in it:
        # clear it first, or ResumeMotion would run those moves now.
        self._clear_and_resume()
        if self._cfg.vel_timeout_s is not None:
            self.set_vel_timeout(self._cfg.vel_timeout_s)
        self.set_joint_vel_limit(self._cfg.joint_vel_limit_percent)
        self.set_cart_lin_vel(self._cfg.cart_lin_vel_mm_s)
        self._call(
            "GetStatusRobot",
            lambda r: r.GetStatusRobot(  # round trip: settings are in
                synchronous_update=True, timeout=self._cfg.command_timeout_s
            ),
        )

    def set_vel_timeout(self, timeout_s: float) -> None:
        """SetVelTimeout, s (the robot accepts 0.001-1 s)."""
        lo, hi = SETTING_RANGES["SetVelTimeout"]
        if not lo <= timeout_s <= hi:
            raise HardwareError(f"robot.vel_timeout_s={timeout_s}: the Meca500 accepts {lo:g}-{hi:g} s")
        self._call("SetVelTimeout", lambda r: r.SetVelTimeout(float(timeout_s)))

    def set_joint_vel_limit(self, percent: float) -> None:
        """SetJointVelLimit, % of the nominal joint speeds (firmware >= 9.3)."""
        if not self._supports_joint_vel_limit:
            log.warning(
                "firmware %s has no SetJointVelLimit; joint_vel_limit_percent=%s ignored",
                self.firmware_version,
                percent,
            )
            return
        self._call("SetJointVelLimit", lambda r: r.SetJointVelLimit(float(percent)))

    def set_cart_lin_vel(self, speed_mm_s: float) -> None:
        """SetCartLinVel, mm/s."""
        self._call("SetCartLinVel", lambda r: r.SetCartLinVel(float(speed_mm_s)))

    def move_pose(self, pose: np.ndarray) -> None:
        """Queues MovePose to ``[x, y, z (mm), alpha, beta, gamma (deg)]``."""
        self._move("MovePose", pose, "pose")

    def move_lin(self, pose: np.ndarray) -> None:
        """Queues MoveLin to ``[x, y, z (mm), alpha, beta, gamma (deg)]``."""
        self._move("MoveLin", pose, "pose")

    def move_joints(self, q_deg: np.ndarray) -> None:
        """Queues MoveJoints to joint positions, deg (6,)."""
        self._move("MoveJoints", q_deg, "q_deg")

    def move_joints_vel(self, qdot_deg_s: np.ndarray) -> None:
        """MoveJointsVel, deg/s (6,); lasts until the velocity timeout."""
        self._move("MoveJointsVel", qdot_deg_s, "qdot_deg_s")

    def wait_idle(self, timeout_s: float) -> None:
        """WaitIdle: blocks until the queue is done.

        Raises:
            HardwareError: not idle within ``timeout_s``.
            RobotError: the robot fell into error meanwhile.
        """
        self._check_error("wait_idle")
        self._call("WaitIdle", lambda r: r.WaitIdle(timeout=timeout_s))
        self._check_error("wait_idle")

    def is_idle(self) -> bool:
        """True when the motion queue is empty and the arm stands still (end of block)."""
        status = self._call(
            "GetStatusRobot", lambda r: r.GetStatusRobot(synchronous_update=True, timeout=self._cfg.command_timeout_s)
        )
        return bool(status.end_of_block_status) and not status.error_status

    def joints_deg(self) -> np.ndarray:
        """GetRtJointPos, deg (6,)."""
        return self._rt("GetRtJointPos")

    def pose(self) -> np.ndarray:
        """GetRtCartPos ``[x, y, z (mm), alpha, beta, gamma (deg)]`` (6,)."""
        return self._rt("GetRtCartPos")

    def cart_vel(self) -> np.ndarray:
        """GetRtCartVel ``[vx, vy, vz (mm/s), wx, wy, wz (deg/s)]`` (6,)."""
        return self._rt("GetRtCartVel")

    def in_error(self) -> bool:
        """Whether the robot reports an error state (cached status, no round trip)."""
        return bool(self._robot.GetStatusRobot(synchronous_update=False).error_status)

    def reset_error(self) -> None:
        """ResetError, then ResumeMotion (an error pauses the motion)."""
        self._call("ResetError", lambda r: r.ResetError())
        self._call("WaitErrorReset", lambda r: r.WaitErrorReset(timeout=self._cfg.command_timeout_s))
        self._errors.clear()
        self._resume()

    def stop(self) -> None:
        """Zero velocity, ClearMotion (decelerates, empties the queue), ResumeMotion.

        Each is confirmed by the robot: on return the arm is stopping and accepts new commands.
        Without a connection there is nothing to send (the controller pauses the motion itself
        when the link drops): logs and returns, so a rig closing after a lost link keeps the
        original error.
        """
        if self._closed or not self._robot.IsConnected():
            log.warning(
                "stop(): no connection to the Meca500 at %s; the controller paused the motion when the link dropped",
                self._cfg.address,
            )
            return
        self._call("MoveJointsVel", lambda r: r.MoveJointsVel(*([0.0] * _N_JOINTS)))
        self._clear_and_resume()

    def close(self) -> None:
        """Zero velocity, PauseMotion, Disconnect. Safe to call twice, never raises."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        try:
            if self._robot.IsConnected():
                self._halt_now()
                self._robot.Disconnect()
        except Exception as e:  # noqa: BLE001 - closing must not mask the original failure
            log.error("while closing the Meca500 connection: %s", e)
        finally:
            atexit.unregister(self.close)
            if self._sigint_installed and threading.current_thread() is threading.main_thread():
                self._restore_sigint_handler()
            self._robot.UnregisterCallbacks()

    # ---------------------------------------------------------------- helpers
    def _move(self, command: str, values: np.ndarray, name: str) -> None:
        """Checks the 6 values, refuses while the robot is in error, sends ``command``."""
        v = _vector(values, name)
        self._check_error(command)
        self._call(command, lambda r: getattr(r, command)(*v))

    def _clear_and_resume(self) -> None:
        """ClearMotion (decelerates, empties the motion queue), then ResumeMotion, each confirmed."""
        self._call("ClearMotion", lambda r: r.ClearMotion())
        self._call("WaitMotionCleared", lambda r: r.WaitMotionCleared(timeout=self._cfg.command_timeout_s))
        self._resume()

    def _resume(self) -> None:
        self._call("ResumeMotion", lambda r: r.ResumeMotion())
        self._call("WaitMotionResumed", lambda r: r.WaitMotionResumed(timeout=self._cfg.command_timeout_s))

    def _halt_now(self) -> None:
        """Zero velocity and PauseMotion, sent without waiting for replies."""
        if not self._robot.IsConnected():
            return
        try:
            self._robot.MoveJointsVel(*([0.0] * _N_JOINTS))
        finally:
            self._robot.PauseMotion()

    def _install_sigint_handler(self) -> None:
        """Replaces the SIGINT handler, remembering the one found (main thread only)."""
        prev = signal.getsignal(signal.SIGINT)
        if prev is None:
            log.warning(
                "SIGINT has a handler installed outside Python, which Python cannot reinstall: leaving it in place, "
                "so Ctrl-C will not halt the Meca500 first (robot.handle_sigint=false silences this)"
            )
            return
        signal.signal(signal.SIGINT, self._on_sigint)
        self._prev_sigint, self._sigint_installed = prev, True

    def _restore_sigint_handler(self) -> None:
        """Puts back the SIGINT handler found at connection, unless another one replaced ours since."""
        self._sigint_installed = False
        if signal.getsignal(signal.SIGINT) != self._on_sigint:
            log.warning("SIGINT handler replaced while the Meca500 was connected: leaving the new one in place")
            return
        if self._prev_sigint is not None:  # never None once installed
            signal.signal(signal.SIGINT, self._prev_sigint)

    def _on_sigint(self, signum: int, frame: Any) -> None:
        try:
            self._halt_now()
        except Exception as e:  # noqa: BLE001 - the interrupt must propagate regardless
            log.error("SIGINT: could not stop the Meca500: %s", e)
        prev = self._prev_sigint
        if callable(prev):
            prev(signum, frame)
        else:
            raise KeyboardInterrupt

    def _check_error(self, what: str) -> None:
        if self._robot.IsConnected() and self.in_error():
            self._raise_robot_error(what)

    def _raise_robot_error(self, what: str, cause: BaseException | None = None) -> None:
        raise self._errors.error(what) from cause

    def _call(self, what: str, fn: Callable[[mdr.Robot], Any]) -> Any:
        """Runs one mecademicpy call, translating its exceptions."""
        if self._closed:
            raise HardwareError(f"{what}: the Meca500 connection at {self._cfg.address} is closed")
        try:
            return fn(self._robot)
        except mdc.MecademicException as e:
            if self._robot.IsConnected() and self.in_error():
                self._raise_robot_error(what, cause=e)
            if isinstance(e, mdc.TimeoutException):
                raise HardwareError(f"{what}: no answer from the Meca500 at {self._cfg.address} in time ({e})") from e
            raise HardwareError(f"{what} failed on the Meca500 at {self._cfg.address}: {type(e).__name__}: {e}") from e
        except OSError as e:
            raise HardwareError(f"{what}: connection to the Meca500 at {self._cfg.address} failed: {e}") from e

    def _rt(self, command: str) -> np.ndarray:
        data = self._call(
            command,
            lambda r: getattr(r, command)(
                synchronous_update=self._cfg.synchronous_reads, timeout=self._cfg.command_timeout_s
            ),
        )
        values = np.asarray(data, dtype=float)
        if values.shape != (_N_JOINTS,):
            raise HardwareError(
                f"{command} returned {values.tolist()}; expected 6 values "
                "(is the robot activated and streaming real-time data?)"
            )
        return values


def _vector(values: np.ndarray, name: str) -> list[float]:
    v = np.asarray(values, dtype=float).reshape(-1)
    if v.shape != (_N_JOINTS,):
        raise HardwareError(f"{name} must have 6 values, got {v.tolist()}")
    if not np.all(np.isfinite(v)):
        raise HardwareError(f"{name} contains NaN/inf: {v.tolist()}; nothing was sent to the robot")
    return [float(x) for x in v]
