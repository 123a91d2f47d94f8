"""Crash-safe frame writer: atomic PNGs and appended, flushed rows, on a writer thread.

Order per frame (one thread, FIFO): encode the PNG (cv2 releases the GIL, so
this overlaps with capture), write it to ``frames/.frame_XXXXXX.png.tmp``,
``os.replace`` it to its final name, then append its labels.csv row, flush and
(optionally) fsync. A process killed at any instant therefore leaves at most
one temp file and PNGs/rows of the trajectory in progress, never a row whose
PNG is missing; :mod:`servonet.data.collect` removes those on resume.
"""

from __future__ import annotations

import csv
import os
import queue
import threading
import zlib
from pathlib import Path
from typing import Mapping

import numpy as np

from servonet.data.format import FRAMES_DIR, HEADER, INT_COLUMNS, LABELS_FILE, frame_name
from servonet.data.image import encode_png
from servonet.errors import DatasetError

__all__ = ["FrameWriter", "format_row"]

_STOP = object()


def format_row(name: str, values: Mapping[str, float], crc: int) -> list[str]:
    """One labels.csv row in HEADER order (ints as ints, floats with 9 significant digits)."""
    out = [name]
    for col in HEADER[1:]:
        if col == "png_crc32":
            out.append(str(crc))
        elif col in INT_COLUMNS:
            out.append(str(int(values[col])))
        else:
            out.append(format(float(values[col]), ".9g"))
    return out


class FrameWriter:
    """Writes frames and rows of a dataset folder in order on a background thread.

    Args:
        folder: dataset folder (``frames/`` is created).
        compression: PNG zlib level 0–9.
        fsync_rows: fsync labels.csv after each row.
        queue_size: frames buffered before :meth:`put` blocks.
    """

    def __init__(self, folder: Path, compression: int, fsync_rows: bool, queue_size: int):
        self.folder = Path(folder)
        self.frames = self.folder / FRAMES_DIR
        self.frames.mkdir(parents=True, exist_ok=True)
        self._compression = compression
        self._fsync = fsync_rows
        labels = self.folder / LABELS_FILE
        new = not labels.exists() or labels.stat().st_size == 0
        self._fh = open(labels, "a", newline="", encoding="utf-8")
        self._csv = csv.writer(self._fh, lineterminator="\n")
        if new:
            self._csv.writerow(HEADER)
            self._sync()
        self._queue: queue.Queue = queue.Queue(maxsize=queue_size)
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="servonet-frame-writer", daemon=True)
        self._thread.start()

    def put(self, index: int, image_rgb: np.ndarray, values: Mapping[str, float]) -> None:
        """Queues frame ``index`` (RGB uint8 HxWx3) and its row values (HEADER columns
        except ``image_filename`` and ``png_crc32``). Raises the writer's error, if any."""
        self._raise()
        self._queue.put((index, image_rgb, dict(values)))

    def drain(self) -> None:
        """Blocks until every queued frame is on disk; raises the writer's error, if any."""
        self._queue.join()
        self._raise()

    def close(self) -> None:
        """Drains, stops the thread and closes labels.csv (safe to call twice)."""
        if self._thread.is_alive():
            self._queue.put(_STOP)
            self._thread.join()
        if not self._fh.closed:
            self._fh.close()
        self._raise()

    def __enter__(self) -> "FrameWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _raise(self) -> None:
        if self._error is not None:
            err, self._error = self._error, None
            raise DatasetError(f"frame writer failed in {self.folder}: {err}") from err

    def _sync(self) -> None:
        self._fh.flush()
        if self._fsync:
            os.fsync(self._fh.fileno())

    def _run(self) -> None:
        while True:
            item = self._queue.get()
            try:
                if item is _STOP:
                    return
                if self._error is None:
                    self._write(*item)
            except BaseException as exc:  # reported to the caller by put/drain/close
                self._error = exc
            finally:
                self._queue.task_done()

    def _write(self, index: int, image_rgb: np.ndarray, values: dict) -> None:
        name = frame_name(index)
        data = encode_png(image_rgb, self._compression)
        tmp = self.frames / f".{name}.tmp"
        with open(tmp, "wb") as fh:
            fh.write(data)
        os.replace(tmp, self.frames / name)
        self._csv.writerow(format_row(name, values, zlib.crc32(data)))
        self._sync()
