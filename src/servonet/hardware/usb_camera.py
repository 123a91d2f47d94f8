"""A USB endoscope (or any stream OpenCV opens) as a :class:`servonet.devices.Camera`.

A grabber thread reads frames as fast as the source delivers them and keeps
only the newest one with its timestamp (``time.monotonic``, the clock of
:class:`servonet.devices.WallClock`), so ``read()`` never returns a frame that
waited in a driver queue. When the source fails (cable pulled, stream dropped)
the thread releases it and reopens it every ``reconnect_delay_s``; meanwhile
``read()`` keeps returning the last frame until it is ``max_frame_age_s`` old,
then raises :class:`~servonet.errors.HardwareError`.

A video file is played at ``fps`` (a stand-in camera) and loops at its end.
"""

from __future__ import annotations

import logging
import os
import threading
import time

import cv2
import numpy as np

from servonet.devices import Frame
from servonet.errors import HardwareError
from servonet.hardware.config import UsbCameraConfig

__all__ = ["UsbCamera"]

log = logging.getLogger(__name__)


class UsbCamera:
    """OpenCV capture with a newest-frame grabber thread; frames are RGB uint8 (H, W, 3).

    Args:
        cfg: the ``camera=usb`` config node (``source`` is a device index or a URL/path).
    """

    def __init__(self, cfg: UsbCameraConfig):
        self._cfg = cfg
        src = str(cfg.source).strip()
        self._source: int | str = int(src) if src.isdigit() else src
        self._is_file = isinstance(self._source, str) and os.path.isfile(self._source)
        self._cond = threading.Condition()
        self._newest: Frame | None = None
        self._count = 0
        self._reconnects = 0
        self._stop = threading.Event()
        self._cap = self._open()
        if self._cap is None:
            raise HardwareError(
                f"camera.source={cfg.source!r}: OpenCV cannot open it (wrong index/URL, device busy, or no such file)"
            )
        self._thread = threading.Thread(target=self._grab_loop, name="usb-camera-grabber", daemon=True)
        self._thread.start()

    @property
    def size_hw(self) -> tuple[int, int]:
        """``(height, width)`` of the delivered frames, px."""
        return (self._cfg.height, self._cfg.width)

    @property
    def reconnects(self) -> int:
        """How many times the source was reopened after a failure."""
        return self._reconnects

    def read(self) -> Frame:
        """The newest frame; waits up to ``read_timeout_s`` for the first one."""
        deadline = time.monotonic() + self._cfg.read_timeout_s
        with self._cond:
            while self._newest is None:
                remaining = deadline - time.monotonic()
                if remaining <= 0 or self._stop.is_set():
                    raise HardwareError(
                        f"camera.source={self._cfg.source!r}: no frame within {self._cfg.read_timeout_s} s"
                    )
                self._cond.wait(remaining)
            frame = self._newest
        age = time.monotonic() - frame.t_s
        if age > self._cfg.max_frame_age_s:
            raise HardwareError(
                f"camera.source={self._cfg.source!r}: newest frame is {age:.2f} s old "
                f"(> camera.max_frame_age_s={self._cfg.max_frame_age_s}); the stream is down"
            )
        return frame

    def close(self) -> None:
        """Stops the grabber and releases the device; safe to call twice."""
        self._stop.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)
        if self._cap is not None:
            self._cap.release()
            self._cap = None
        with self._cond:
            self._cond.notify_all()

    def __enter__(self) -> UsbCamera:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---------------------------------------------------------------- internals
    def _open(self) -> cv2.VideoCapture | None:
        if isinstance(self._source, str) and not self._is_file:  # a network stream: bounded waits
            timeout_ms = int(1000 * self._cfg.stream_timeout_s)
            cap = cv2.VideoCapture(
                self._source,
                cv2.CAP_FFMPEG,
                [cv2.CAP_PROP_OPEN_TIMEOUT_MSEC, timeout_ms, cv2.CAP_PROP_READ_TIMEOUT_MSEC, timeout_ms],
            )
        else:
            cap = cv2.VideoCapture(self._source)
        if not cap.isOpened():
            cap.release()
            return None
        if isinstance(self._source, int):
            cap.set(cv2.CAP_PROP_FRAME_WIDTH, self._cfg.width)
            cap.set(cv2.CAP_PROP_FRAME_HEIGHT, self._cfg.height)
            cap.set(cv2.CAP_PROP_FPS, self._cfg.fps)
            cap.set(cv2.CAP_PROP_BUFFERSIZE, 1)
        return cap

    def _grab_loop(self) -> None:
        period_s = 1.0 / self._cfg.fps
        next_t = time.monotonic()
        while not self._stop.is_set():
            ok, bgr = (False, None) if self._cap is None else self._cap.read()
            if not ok or bgr is None:
                if self._is_file and self._cap is not None and self._count > 0:
                    self._cap.set(cv2.CAP_PROP_POS_FRAMES, 0)  # loop the stand-in video
                    continue
                self._reconnect()
                continue
            t_s = time.monotonic()
            self._publish(bgr, t_s)
            if self._is_file:  # a file has no device pacing: play it at fps
                next_t = max(next_t + period_s, t_s)
                self._stop.wait(max(0.0, next_t - time.monotonic()))

    def _publish(self, bgr: np.ndarray, t_s: float) -> None:
        h, w = self.size_hw
        if bgr.shape[:2] != (h, w):
            bgr = cv2.resize(bgr, (w, h), interpolation=cv2.INTER_AREA)
        rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        with self._cond:
            self._newest = Frame(image=rgb, t_s=t_s, index=self._count)
            self._count += 1
            self._cond.notify_all()

    def _reconnect(self) -> None:
        if self._cap is not None:
            self._cap.release()
            self._cap = None
        log.warning("camera.source=%r: read failed, reopening in %.2f s", self._cfg.source, self._cfg.reconnect_delay_s)
        while not self._stop.wait(self._cfg.reconnect_delay_s):
            cap = self._open()
            if cap is not None:
                self._cap = cap
                self._reconnects += 1
                log.info("camera.source=%r: reopened (reconnect %d)", self._cfg.source, self._reconnects)
                return
