"""The OpenCV camera adapter: a video file written here, a synthetic MJPEG stream that
drops and comes back, and the protocol twin's endoscope stream."""

from __future__ import annotations

import threading
import time

import cv2
import numpy as np
import pytest

from servonet.errors import HardwareError
from servonet.hardware import UsbCamera, UsbCameraConfig
from servonet.twin import MjpegServer

pytestmark = pytest.mark.timeout(60)

N_FRAMES = 30
STEP = 8  # grey-level step between frames: frame k has blue = STEP * k


def _code(rgb: np.ndarray) -> int:
    """Frame number encoded in the blue channel (RGB index 2)."""
    return int(round(float(rgb[..., 2].mean()) / STEP))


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
        time.sleep(0.5)
        later = cam.read()
        t_read = time.monotonic()
        # the file plays at 30 fps: ~15 frames later, and the one handed out is the newest
        assert 8 <= later.index - first.index <= 22
        assert t_read - later.t_s < 0.2  # a few frame periods at most, on a loaded machine
        assert _code(later.image) == later.index % N_FRAMES  # content matches the counter
        time.sleep(0.8)  # past the end of the 1 s file: it loops
        looped = cam.read()
        assert looped.index >= N_FRAMES and _code(looped.image) == looped.index % N_FRAMES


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
        time.sleep(0.5)
        frame = cam.read()
        assert (pub.n - 1 - _code(frame.image)) % 32 <= 2  # within 2 frames of the newest published
        port = server.port
        pub.close()
        server.close()  # the stream drops
        time.sleep(0.8)
        with pytest.raises(HardwareError, match="old"):
            cam.read()
        server = MjpegServer("127.0.0.1", port)
        pub = Publisher(server, start=7)
        deadline = time.monotonic() + 10
        while cam.reconnects == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert cam.reconnects >= 1
        time.sleep(0.3)
        frame = cam.read()
        assert time.monotonic() - frame.t_s < 0.2
        assert (pub.n - 1 - _code(frame.image)) % 32 <= 2
    finally:
        cam.close()
        pub.close()
        server.close()


def test_twin_endoscope_stream_reaches_the_usb_adapter(start_twin):
    twin = start_twin("mjpeg_port=0")
    with UsbCamera(UsbCameraConfig(source=twin.stream_url)) as cam:
        time.sleep(0.3)
        frame = cam.read()
        served = cv2.cvtColor(
            cv2.imdecode(np.frombuffer(twin.mjpeg.latest_jpeg(), np.uint8), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB
        )
    assert frame.image.shape == (480, 640, 3)
    assert frame.image.std() > 5.0  # a rendered scene, not a blank
    # the arm stands still, so the newest served frame is the one the adapter holds
    assert np.abs(frame.image.astype(int) - served.astype(int)).mean() < 1.0
