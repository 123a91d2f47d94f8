"""Staged, crash-safe writing of one trajectory, and its commit into the dataset.

A trajectory is recorded into a stage folder of its own (under
``.staging/`` of the dataset): :class:`StageWriter` encodes each frame's PNG
on a writer thread (cv2 releases the GIL, so encoding overlaps capture),
writes it to a temp file and ``os.replace``-s it to ``frame_XXXXXX.png``
(the frame's index *within the trajectory*), then appends its row to the
stage's ``rows.csv`` and flushes. :func:`commit_stage` moves a finished stage
into the dataset: it renames the PNGs to their dataset-wide names and appends
the rows to ``labels.csv`` in one write. A process killed at any instant
leaves the dataset's committed part intact plus stage folders, PNGs past the
last committed frame and a ``labels.csv`` tail, all of which
:mod:`servonet.data.collect` removes on resume before redoing the trajectory.
"""

from __future__ import annotations

import csv
import io
import os
import queue
import threading
import zlib
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from servonet.data.format import FRAMES_DIR, HEADER, INT_COLUMNS, LABELS_FILE, frame_name
from servonet.data.image import encode_png
from servonet.errors import DatasetError

__all__ = ["StageWriter", "commit_stage", "format_row", "STAGE_ROWS_FILE"]

STAGE_ROWS_FILE = "rows.csv"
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


class StageWriter:
    """Writes one trajectory's frames and rows into a stage folder, in order, on a thread.

    Args:
        stage: the stage folder (created; must not hold another trajectory).
        compression: PNG zlib level 0–9.
        png_filter: PNG row filter (see :func:`servonet.data.image.encode_png`).
        queue_size: frames buffered before :meth:`put` blocks.
    """

    def __init__(self, stage: Path, compression: int, png_filter: str, queue_size: int):
        self.stage = Path(stage)
        self.stage.mkdir(parents=True, exist_ok=False)
        self._compression = compression
        self._filter = png_filter
        # open for the writer's lifetime, closed by close()
        self._fh = open(self.stage / STAGE_ROWS_FILE, "w", newline="", encoding="utf-8")  # noqa: SIM115
        self._csv = csv.writer(self._fh, lineterminator="\n")
        self._count = 0
        self._queue: queue.Queue = queue.Queue(maxsize=queue_size)
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="servonet-stage-writer", daemon=True)
        self._thread.start()

    def put(self, image_rgb: np.ndarray, values: Mapping[str, float]) -> None:
        """Queues the next frame and its row values; raises the writer's error, if any.

        Args:
            image_rgb: the frame, RGB uint8 (H, W, 3).
            values: the row's HEADER columns except ``image_filename`` and ``png_crc32``.
        """
        self._raise()
        self._queue.put((self._count, image_rgb, dict(values)))
        self._count += 1

    def close(self) -> int:
        """Writes everything queued, stops the thread, closes rows.csv (safe to call twice).

        Returns:
            Number of frames in the stage.

        Raises:
            DatasetError: a PNG or row could not be written.
        """
        if self._thread.is_alive():
            self._queue.put(_STOP)
            self._thread.join()
        if not self._fh.closed:
            self._fh.close()
        self._raise()
        return self._count

    def __enter__(self) -> StageWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _raise(self) -> None:
        if self._error is not None:
            err, self._error = self._error, None
            raise DatasetError(f"frame writer failed in {self.stage}: {err}") from err

    def _run(self) -> None:
        while True:
            item = self._queue.get()
            if item is _STOP:
                return
            if self._error is None:
                try:
                    self._write(*item)
                except BaseException as exc:  # noqa: BLE001 - reported to the caller by put/close
                    self._error = exc

    def _write(self, index: int, image_rgb: np.ndarray, values: dict) -> None:
        name = frame_name(index)
        data = encode_png(image_rgb, self._compression, self._filter)
        tmp = self.stage / f".{name}.tmp"
        with open(tmp, "wb") as fh:
            fh.write(data)
        os.replace(tmp, self.stage / name)
        self._csv.writerow(format_row(name, values, zlib.crc32(data)))
        self._fh.flush()


def commit_stage(stage: Path, dataset: Path, first_index: int, fsync: bool) -> int:
    """Moves a finished stage into the dataset as frames ``first_index`` … and their rows.

    The PNGs are renamed first, then the rows (renamed likewise) are appended
    to ``labels.csv`` in one write, with the header first if the file is new
    or empty. The stage folder is left (empty but for rows.csv) for the caller
    to remove once the progress file records the commit.

    Args:
        stage: folder written by :class:`StageWriter` (closed).
        dataset: the dataset folder.
        first_index: dataset-wide index of the stage's first frame.
        fsync: fsync labels.csv after appending.

    Returns:
        Number of frames committed.

    Raises:
        DatasetError: the stage's rows and PNGs do not match.
    """
    stage, dataset = Path(stage), Path(dataset)
    rows = list(csv.reader(io.StringIO((stage / STAGE_ROWS_FILE).read_text(encoding="utf-8"))))
    pngs = sorted(p.name for p in stage.glob("frame_*.png"))
    expected = [frame_name(k) for k in range(len(rows))]
    if [r[0] for r in rows] != expected or pngs != expected:
        raise DatasetError(
            f"{stage}: {len(rows)} rows and {len(pngs)} PNGs do not match frame for frame; "
            "the stage is incomplete (rerun the collection to redo it)"
        )
    frames = dataset / FRAMES_DIR
    frames.mkdir(parents=True, exist_ok=True)
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    labels = dataset / LABELS_FILE
    if not labels.exists() or labels.stat().st_size == 0:
        writer.writerow(HEADER)
    for k, row in enumerate(rows):
        name = frame_name(first_index + k)
        os.replace(stage / row[0], frames / name)
        writer.writerow([name, *row[1:]])
    with open(labels, "a", newline="", encoding="utf-8") as fh:
        fh.write(out.getvalue())
        fh.flush()
        if fsync:
            os.fsync(fh.fileno())
    return len(rows)
