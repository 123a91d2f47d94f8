"""A Bota Systems force/torque sensor through bota-driver, as a :class:`servonet.devices.ForceSensor`.

The driver is built from its JSON configuration file (``driver_config``:
product, serial, communication interface, sensor operation), configured, tared
once (``tare_on_start``) and activated. One reader thread owns the driver: it
polls ``read_frame`` every ``poll_period_s`` (the sensor streams at a few hundred
Hz; a frame with timestamp 0 means the buffer was empty), checks each frame's
status flags and keeps only the newest. It does not use ``read_frame_blocking``:
that call holds the GIL while it waits (measured here: 1 ms sleeps in another
thread took 7.8 ms on average instead of 2.0 ms, which starves the protocol
twin and the servo loop); ``tare()``
asks that thread to deactivate, tare and reactivate, because the driver tares
only while inactive. ``read()`` raises :class:`~servonet.errors.HardwareError`
for a frame flagged invalid or over range, or when no frame arrived for
``max_frame_age_s`` (a dead sensor must not look like zero force).

The driver's ``Bota_Dummy`` interface (``conf/force_sensor/bota_dummy.json``)
stands in for a sensor: it streams noise around a fixed offset.
"""

from __future__ import annotations

import logging
import threading
import time
from pathlib import Path

import numpy as np

from servonet.conf import CONF_DIR
from servonet.devices import Wrench
from servonet.errors import HardwareError
from servonet.hardware.config import BotaConfig
from servonet.hardware.sdk import missing_sdk

try:
    import bota_driver as bd
except ImportError as exc:
    raise missing_sdk("bota-driver", "force_sensor=bota") from exc

__all__ = ["BotaForceSensor", "resolve_config_file"]

log = logging.getLogger(__name__)


def resolve_config_file(path: str) -> Path:
    """The driver JSON: absolute as given, else under :data:`servonet.conf.CONF_DIR`, else the cwd."""
    p = Path(path)
    for candidate in [p] if p.is_absolute() else [CONF_DIR / p, Path.cwd() / p]:
        if candidate.is_file():
            return candidate
    raise HardwareError(
        f"force_sensor.config_file={path!r}: no such file (looked in {CONF_DIR} "
        "and the working directory); point it at the sensor's bota-driver JSON"
    )


class BotaForceSensor:
    """Newest tared wrench of a Bota sensor, in the sensor frame (N, N*m).

    Args:
        cfg: the ``force_sensor=bota`` config node.
    """

    def __init__(self, cfg: BotaConfig):
        self._cfg = cfg
        path = resolve_config_file(cfg.config_file)
        try:
            self._driver = bd.BotaDriver(str(path))
        except RuntimeError as e:
            raise HardwareError(f"bota-driver rejected force_sensor.config_file={str(path)!r}: {e}") from e
        self._expect(self._driver.configure(), "configure", path)
        if cfg.tare_on_start:
            self._expect(self._driver.tare(), "tare", path)
        self._expect(self._driver.activate(), "activate", path)
        self._path = path
        self._cond = threading.Condition()
        self._newest: Wrench | None = None
        self._bad_status: str | None = None
        self._failure: str | None = None
        self._tare_request: threading.Event | None = None
        self._tare_ok = False
        self._stop = threading.Event()
        self._closed = False
        self._thread = threading.Thread(target=self._read_loop, name="bota-reader", daemon=True)
        self._thread.start()

    def read(self) -> Wrench:
        """The newest tared wrench; waits up to ``read_timeout_s`` for the first frame."""
        deadline = time.monotonic() + self._cfg.read_timeout_s
        with self._cond:
            while self._newest is None and self._failure is None:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    break
                self._cond.wait(remaining)
            wrench, bad, failure = self._newest, self._bad_status, self._failure
        if failure is not None:
            raise HardwareError(f"Bota sensor ({self._path}): {failure}")
        if wrench is None:
            raise HardwareError(f"Bota sensor ({self._path}): no frame within {self._cfg.read_timeout_s} s")
        if bad is not None:
            raise HardwareError(
                f"Bota sensor ({self._path}): newest frame flagged {bad}; check the mounting, load range and cable"
            )
        age = time.monotonic() - wrench.t_s
        if age > self._cfg.max_frame_age_s:
            raise HardwareError(
                f"Bota sensor ({self._path}): newest frame is {age:.2f} s old "
                f"(> force_sensor.max_frame_age_s={self._cfg.max_frame_age_s})"
            )
        return wrench

    def tare(self) -> None:
        """Takes the current load as zero (deactivate, tare, reactivate in the reader thread)."""
        done = threading.Event()
        with self._cond:
            if self._closed:
                raise HardwareError("Bota sensor: tare() after close()")
            self._tare_request = done
            self._newest = None
        if not done.wait(self._cfg.read_timeout_s + 5.0) or not self._tare_ok:
            raise HardwareError(f"Bota sensor ({self._path}): tare failed")

    def close(self) -> None:
        """Stops streaming and shuts the driver down; safe to call twice."""
        with self._cond:
            if self._closed:
                return
            self._closed = True
        self._stop.set()
        self._thread.join(timeout=5.0)

    def __enter__(self) -> BotaForceSensor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---------------------------------------------------------------- internals
    @staticmethod
    def _expect(ok: bool, step: str, path: Path) -> None:
        if not ok:
            raise HardwareError(f"bota-driver {step}() failed for {path}; see the driver's log above")

    def _read_loop(self) -> None:
        try:
            while not self._stop.is_set():
                if self._tare_request is not None:
                    self._do_tare()
                    continue
                try:
                    frame = self._driver.read_frame()
                except RuntimeError as e:
                    with self._cond:
                        self._failure = f"read failed: {e}"
                        self._cond.notify_all()
                    return
                if frame.timestamp != 0:  # 0: no new frame in the driver's buffer
                    self._publish(frame)
                self._stop.wait(self._cfg.poll_period_s)
        finally:
            self._driver.deactivate()
            self._driver.shutdown()

    def _publish(self, frame: bd.BotaFrame) -> None:
        st = frame.status
        flags = [name for name in ("invalid", "overrange") if getattr(st, name)]
        wrench = Wrench(
            force_n=np.asarray(frame.force, dtype=float),
            torque_nm=np.asarray(frame.torque, dtype=float),
            t_s=time.monotonic(),
        )
        with self._cond:
            self._bad_status = ",".join(flags) if flags else None
            self._newest = wrench
            self._cond.notify_all()

    def _do_tare(self) -> None:
        request = self._tare_request
        ok = self._driver.deactivate() and self._driver.tare() and self._driver.activate()
        with self._cond:
            self._tare_ok = bool(ok)
            self._tare_request = None
        if request is not None:  # set by tare() before the reader thread gets here
            request.set()
