"""The OpenCV camera adapter.

Against a video file written here, a synthetic MJPEG stream that drops and comes back,
and the protocol twin's endoscope stream.
"""

from __future__ import annotations

import threading
import time

import cv2
import numpy as np
import pytest

from polling import wait_until
from servonet.errors import HardwareError
from servonet.hardware import UsbCamera, UsbCameraConfig
from servonet.twin import MjpegServer

pytestmark = pytest.mark.timeout(60)

N_FRAMES = 30
STEP = 8  # grey-level step between frames: frame k has blue = STEP * k


def _code(rgb: np.ndarray) -> int:
    """Frame number encoded in the blue channel (RGB index 2)."""
    return round(float(rgb[..., 2].mean()) / STEP)


@pytest.fixture(scope="module")
def video_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("camera") / "probe.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (320, 240))
    assert writer.isOpened()
    for k in range(N_FRAMES):
        bgr = np.zeros((240, 320, 3), np.uint8)
        bgr[..., 0] = STEP * k  # blue in OpenCV's BGR order
        writer.write(bgr)
    writer.release()
    return path


def test_video_file_newest_frame_rgb_and_size(video_file):
    with UsbCamera(UsbCameraConfig(source=str(video_file), fps=30.0)) as cam:
        first = cam.read()
        assert first.image.shape == (480, 640, 3) and first.image.dtype == np.uint8  # resized to config
        assert cam.size_hw == (480, 640)
        assert float(first.image[..., 0].mean()) < 3.0  # red stays empty: BGR -> RGB happened
        t_first = time.monotonic()
        later = wait_until(lambda: _newer(cam, first.index + 14), 5.0, "15 frames after the first")
        t_read = time.monotonic()
        # the file plays at 30 fps (16-44 fps accepted on a loaded machine), not as fast as it decodes
        assert 15 / 44 <= t_read - t_first <= 15 / 16
        assert t_read - later.t_s < 0.2  # the one handed out is the newest: a few frame periods at most
        assert _code(later.image) == later.index % N_FRAMES  # content matches the counter
        looped = wait_until(lambda: _newer(cam, N_FRAMES), 5.0, "a frame past the end of the 1 s file")
        assert _code(looped.image) == looped.index % N_FRAMES  # it loops


def _newer(cam: UsbCamera, index: int):
    """The newest frame if its index is at least ``index``, else None."""
    frame = cam.read()
    return frame if frame.index >= index else None


def _fresh(cam: UsbCamera):
    """The newest frame, or None while the adapter refuses it as too old."""
    try:
        return cam.read()
    except HardwareError:
        return None


def _refusal(cam: UsbCamera) -> HardwareError | None:
    """The error ``read`` raises, or None while it still hands out a frame."""
    try:
        cam.read()
    except HardwareError as e:
        return e
    return None


def test_bad_source_is_a_hardware_error(tmp_path):
    with pytest.raises(HardwareError, match="cannot open"):
        UsbCamera(UsbCameraConfig(source=str(tmp_path / "missing.avi")))


class Publisher:
    """Publishes frames numbered 0, 1, ... (blue = STEP * (n % 32)) at 30 Hz into a server."""

    def __init__(self, server: MjpegServer, start: int = 0):
        self.server, self.n = server, start
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while not self.stop.wait(1 / 30):
            img = np.zeros((480, 640, 3), np.uint8)
            img[..., 2] = STEP * (self.n % 32)
            self.server.publish(img)
            self.n += 1

    def close(self) -> None:
        self.stop.set()
        self.thread.join()


def test_mjpeg_stream_newest_frame_and_reconnect():
    server = MjpegServer("127.0.0.1", 0)
    pub = Publisher(server)
    cam = UsbCamera(UsbCameraConfig(source=server.url, max_frame_age_s=0.5, reconnect_delay_s=0.2))
    try:
        frame = cam.read()  # waits for the first frame
        assert (pub.n - 1 - _code(frame.image)) % 32 <= 2  # within 2 frames of the newest published
        port = server.port
        pub.close()
        server.close()  # the stream drops
        refused = wait_until(lambda: _refusal(cam), 5.0, "read() to refuse the last frame as too old")
        assert "s old (> camera.max_frame_age_s=0.5); the stream is down" in str(refused)
        server = MjpegServer("127.0.0.1", port)
        pub = Publisher(server, start=7)
        wait_until(lambda: cam.reconnects >= 1, 10.0, "the adapter to reconnect")
        frame = wait_until(lambda: _fresh(cam), 5.0, "a frame of the new stream")
        assert time.monotonic() - frame.t_s < 0.2
        assert (pub.n - 1 - _code(frame.image)) % 32 <= 2
    finally:
        cam.close()
        pub.close()
        server.close()


def test_twin_endoscope_stream_reaches_the_usb_adapter(start_twin):
    twin = start_twin("mjpeg_port=0")
    with UsbCamera(UsbCameraConfig(source=twin.stream_url)) as cam:
        frame = cam.read()  # waits for the first frame
        served = cv2.cvtColor(
            cv2.imdecode(np.frombuffer(twin.mjpeg.latest_jpeg(), np.uint8), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB
        )
    assert frame.image.shape == (480, 640, 3)
    assert frame.image.std() > 5.0  # a rendered scene, not a blank
    # the arm stands still, so the newest served frame is the one the adapter holds
    assert np.abs(frame.image.astype(int) - served.astype(int)).mean() < 1.0
