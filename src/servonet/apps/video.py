"""Videos of an episode: the endoscope frames each tick used and the simulated scene.

A :class:`VideoRecorder` is the ``recorder`` of
:func:`servonet.control.episode.run_episode`; it writes ``endoscope.mp4`` and
(sim only) ``scene.mp4`` into the run's folder. A Ctrl-C that lands while a
tick's frames are drawn and handed to the encoders (or while one starts) waits
until they are written: an interrupted write leaves an mp4 without its index,
which no player opens, and a tick recorded in steps.csv without its frame
(both seen under load in the SIGINT fault test).
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from servonet.apps.overlay import draw_overlay

__all__ = ["VideoRecorder"]


@contextmanager
def _sigint_held() -> Iterator[None]:
    """Holds a Ctrl-C until the block ends, then raises it as it would have been.

    Only where Python's own handler is in place (main thread): a handler that
    stops the real arm (:mod:`servonet.hardware.meca500`) is never delayed.
    """
    if threading.current_thread() is not threading.main_thread() or (
        signal.getsignal(signal.SIGINT) is not signal.default_int_handler
    ):
        yield
        return
    held: list[int] = []
    signal.signal(signal.SIGINT, lambda signum, _frame: held.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        if held:
            raise KeyboardInterrupt


class VideoRecorder:
    """Streams the endoscope frames (and the sim scene view) of each tick to mp4.

    Args:
        out_dir: folder for ``endoscope.mp4`` / ``scene.mp4``.
        fps: frame rate of the videos (1 / dt plays in real time).
        endoscope: write the camera frames the ticks used.
        scene: render the world's external camera (sim only).
        every: keep one tick in ``every``.
        overlay: draw the predicted velocity and the loop's state on the endoscope frames
            (:func:`servonet.apps.overlay.draw_overlay`, as the Rerun view shows them).
    """

    def __init__(
        self,
        out_dir: str | Path,
        fps: float,
        endoscope: bool = True,
        scene: bool = True,
        every: int = 1,
        overlay: bool = True,
    ):
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.fps = fps
        self.endoscope = endoscope
        self.scene = scene
        self.every = max(1, int(every))
        self.overlay = overlay
        self._writers: dict[str, Any] = {}
        self._n = 0

    def _write(self, name: str, image: np.ndarray) -> None:
        import imageio.v2 as imageio

        if name not in self._writers:
            self._writers[name] = imageio.get_writer(
                self.out_dir / f"{name}.mp4", fps=self.fps, codec="libx264", quality=7, macro_block_size=16
            )
        self._writers[name].append_data(np.asarray(image))

    def add(self, frame: Any, rig: Any, record: dict) -> None:
        """Adds one tick (``frame`` is the camera Frame the tick used, or None)."""
        self._n += 1
        if (self._n - 1) % self.every:
            return
        with _sigint_held():  # a tick's frames are written whole, in every video, or not at all
            if self.endoscope and frame is not None:
                self._write("endoscope", draw_overlay(frame.image, record) if self.overlay else frame.image)
            world = getattr(rig, "world", None)
            if self.scene and world is not None:
                self._write("scene", world.render_scene())

    def close(self) -> list[Path]:
        """Finishes the files; returns their paths."""
        paths = []
        for name, writer in self._writers.items():
            writer.close()
            paths.append(self.out_dir / f"{name}.mp4")
        self._writers = {}
        return paths
