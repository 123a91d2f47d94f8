"""Decoded-frame cache: each PNG decoded once into a memory-mapped uint8 ``.npy``.

The cache of a dataset folder at network size ``(H, W)`` is
``<cache_dir>/<content_hash>_<H>x<W>.npy`` holding ``(N, H, W, 3)`` uint8 RGB in
labels.csv row order. The key is the folder's content hash (labels.csv, whose
rows carry each PNG's CRC-32), so an edited dataset gets a new cache and an
unchanged one is never decoded again, by later epochs or later runs. Building
writes a temp file in ``cache_dir`` and ``os.replace``-s it, so a crash never
leaves a half-written cache under the final name. While building, each PNG's
CRC-32 is compared with its row's, so a cache is only made of the bytes the
dataset was collected with.
"""

from __future__ import annotations

import logging
import os
import zlib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from servonet.data import image as image_ops
from servonet.data.check import LabelTable
from servonet.data.format import FRAMES_DIR
from servonet.errors import DatasetError

__all__ = ["cache_path", "open_cache"]

log = logging.getLogger(__name__)


def cache_path(cache_dir: Path, dataset_hash: str, image_hw: tuple[int, int]) -> Path:
    """``<cache_dir>/<dataset_hash>_<H>x<W>.npy``."""
    return Path(cache_dir) / f"{dataset_hash}_{int(image_hw[0])}x{int(image_hw[1])}.npy"


def _valid(path: Path, shape: tuple[int, ...]) -> bool:
    try:
        arr = np.load(path, mmap_mode="r")
    except (OSError, ValueError):
        return False
    return arr.shape == shape and arr.dtype == np.uint8


def _fill(tmp: Path, frames: Path, table: LabelTable, shape: tuple[int, ...], workers: int) -> None:
    """Decodes every frame into a new ``.npy`` memmap at ``tmp``, flushed and closed on return."""
    out = np.lib.format.open_memmap(tmp, mode="w+", dtype=np.uint8, shape=shape)

    def fill(i: int) -> None:
        file = frames / table.names[i]
        where = f"{file} (labels.csv line {int(table.lines[i])})"
        data = file.read_bytes()
        if zlib.crc32(data) != int(table.ints["png_crc32"][i]):
            raise DatasetError(f"{where}: CRC-32 differs from labels.csv png_crc32; the PNG changed after collection")
        out[i] = image_ops.preprocess_image(image_ops.decode_png(data, where), (shape[1], shape[2]))

    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        list(pool.map(fill, range(shape[0])))
    out.flush()


def _build(folder: Path, table: LabelTable, path: Path, shape: tuple[int, ...], workers: int) -> None:
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.npy")
    try:
        _fill(tmp, Path(folder) / FRAMES_DIR, table, shape, workers)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def open_cache(
    folder: Path,
    table: LabelTable,
    dataset_hash: str,
    image_hw: tuple[int, int],
    cache_dir: Path,
    workers: int,
) -> Path:
    """Path of the folder's cache at ``image_hw``, built first if missing or invalid.

    Args:
        folder: dataset folder (already validated).
        table: its parsed labels (row order = cache order).
        dataset_hash: its content hash.
        image_hw: network input ``(H, W)`` px.
        cache_dir: cache folder (created).
        workers: decoding threads.

    Returns:
        Path of a valid ``(N, H, W, 3)`` uint8 ``.npy`` (open it with ``np.load(mmap_mode="r")``).
    """
    cache_dir = Path(cache_dir)
    cache_dir.mkdir(parents=True, exist_ok=True)
    path = cache_path(cache_dir, dataset_hash, image_hw)
    shape = (len(table), int(image_hw[0]), int(image_hw[1]), 3)
    if _valid(path, shape):
        return path
    log.info("building frame cache %s from %d PNGs in %s", path, shape[0], folder)
    _build(Path(folder), table, path, shape, workers)
    return path
