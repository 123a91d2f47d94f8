"""MJPEG over HTTP: the twin's endoscope frames as a stream ``cv2.VideoCapture(url)`` opens.

``GET /stream.mjpg`` (any path) answers ``multipart/x-mixed-replace`` with one
JPEG part per published frame; a client that falls behind skips to the newest
frame (nothing queues). :meth:`MjpegServer.close` ends every open stream, so a
client sees the stream drop, which is what the camera adapter's reconnect test
needs.
"""

from __future__ import annotations

import logging
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import cv2
import numpy as np

from servonet.errors import ConfigError

__all__ = ["MjpegServer"]

log = logging.getLogger(__name__)

_BOUNDARY = "servonetframe"
_WAIT_S = 1.0  # a handler re-checks for shutdown at least this often


class MjpegServer:
    """Serves the newest published RGB frame as MJPEG on ``http://host:port/stream.mjpg``.

    Args:
        host: listen address.
        port: TCP port (0 picks a free one; see :attr:`port`).
        jpeg_quality: 1-100.
    """

    def __init__(self, host: str, port: int, jpeg_quality: int = 90):
        if not 1 <= jpeg_quality <= 100:
            raise ConfigError(f"jpeg_quality={jpeg_quality}: use 1-100")
        self._quality = int(jpeg_quality)
        self._cond = threading.Condition()
        self._jpeg: bytes | None = None
        self._seq = 0
        self._closed = False
        outer = self

        class Handler(BaseHTTPRequestHandler):
            def do_GET(self) -> None:
                outer._stream(self)

            def log_message(self, fmt: str, *args: object) -> None:
                log.debug("mjpeg: " + fmt, *args)

        try:
            self._httpd = ThreadingHTTPServer((host, port), Handler)
        except OSError as e:
            raise ConfigError(f"MJPEG port {host}:{port} is not free ({e}); pick another mjpeg_port=") from e
        self._httpd.daemon_threads = True
        self.host = host
        self.port = int(self._httpd.server_address[1])
        self._thread = threading.Thread(target=self._httpd.serve_forever, name="twin-mjpeg", daemon=True)
        self._thread.start()

    @property
    def url(self) -> str:
        """The stream URL."""
        return f"http://{self.host}:{self.port}/stream.mjpg"

    def latest_jpeg(self) -> bytes | None:
        """The newest published frame as served (JPEG bytes), or None before the first."""
        with self._cond:
            return self._jpeg

    def publish(self, image_rgb: np.ndarray) -> None:
        """Makes an RGB uint8 (H, W, 3) frame the newest one."""
        ok, buf = cv2.imencode(
            ".jpg", cv2.cvtColor(image_rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, self._quality]
        )
        if not ok:
            raise ConfigError("cv2.imencode could not encode the frame as JPEG")
        with self._cond:
            self._jpeg = buf.tobytes()
            self._seq += 1
            self._cond.notify_all()

    def close(self) -> None:
        """Ends every stream and stops listening; safe to call twice."""
        with self._cond:
            if self._closed:
                return
            self._closed = True
            self._cond.notify_all()
        self._httpd.shutdown()
        self._httpd.server_close()
        self._thread.join(timeout=2.0)

    def _stream(self, handler: BaseHTTPRequestHandler) -> None:
        handler.send_response(200)
        handler.send_header("Content-Type", f"multipart/x-mixed-replace; boundary={_BOUNDARY}")
        handler.send_header("Cache-Control", "no-cache")
        handler.send_header("Connection", "close")
        handler.end_headers()
        seen = 0
        while True:
            with self._cond:
                while self._seq == seen and not self._closed:
                    self._cond.wait(_WAIT_S)
                if self._closed:
                    break
                jpeg, seen = self._jpeg, self._seq
            if jpeg is None:  # nothing published yet
                continue
            part = (
                (f"--{_BOUNDARY}\r\nContent-Type: image/jpeg\r\nContent-Length: {len(jpeg)}\r\n\r\n").encode("ascii")
                + jpeg
                + b"\r\n"
            )
            try:
                handler.wfile.write(part)
                handler.wfile.flush()
            except OSError:
                break
        handler.close_connection = True
