"""The dataset folder format (thesis Tables 4.1 and 6.1).

A dataset folder holds::

    frames/frame_000000.png ...   640x480 RGB PNGs (the size is in meta.json)
    labels.csv                    one row per frame, columns HEADER
    meta.json                     every parameter; ``content_hash`` once complete
    progress.json                 collection progress (resume point)
    .staging/                     trajectories being recorded (only while collecting)

``labels.csv`` starts with exactly ``image_filename, v_task_1 … v_task_6``
(normalized twist: linear part then angular part, each unit or zero), then
the trajectory/cell bookkeeping, the time since the trajectory's MoveLin was sent
(s, rig clock; equal across serial, parallel and resumed collections), the measured
TCP pose (mm, deg), the raw GetRtCartVel twist (mm/s, deg/s), the joints (deg),
the blank flag (die absent, label zero) and the CRC-32 of the PNG file's bytes.
Because each row carries its PNG's CRC, the SHA-256 of labels.csv is a content
hash of the whole dataset (:func:`content_hash`).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import struct
from pathlib import Path
from typing import Any

from servonet.errors import DatasetError

__all__ = [
    "FORMAT_VERSION",
    "FRAMES_DIR",
    "LABELS_FILE",
    "META_FILE",
    "PROGRESS_FILE",
    "LABEL_COLUMNS",
    "POSE_COLUMNS",
    "TWIST_COLUMNS",
    "JOINT_COLUMNS",
    "INT_COLUMNS",
    "FLOAT_COLUMNS",
    "HEADER",
    "FRAME_NAME_RE",
    "frame_name",
    "write_json_atomic",
    "read_meta",
    "content_hash",
    "png_header",
]

FORMAT_VERSION = 1
FRAMES_DIR = "frames"
LABELS_FILE = "labels.csv"
META_FILE = "meta.json"
PROGRESS_FILE = "progress.json"

LABEL_COLUMNS = [f"v_task_{i}" for i in range(1, 7)]
POSE_COLUMNS = ["tcp_x", "tcp_y", "tcp_z", "tcp_alpha", "tcp_beta", "tcp_gamma"]
TWIST_COLUMNS = ["vx_mm_s", "vy_mm_s", "vz_mm_s", "wx_deg_s", "wy_deg_s", "wz_deg_s"]
JOINT_COLUMNS = [f"q{i}_deg" for i in range(1, 7)]
INT_COLUMNS = ["trajectory", "cell_row", "cell_col", "blank", "png_crc32"]
FLOAT_COLUMNS = [*LABEL_COLUMNS, "t_s", *POSE_COLUMNS, *TWIST_COLUMNS, *JOINT_COLUMNS]
HEADER = [
    "image_filename",
    *LABEL_COLUMNS,
    "trajectory",
    "cell_row",
    "cell_col",
    "t_s",
    *POSE_COLUMNS,
    *TWIST_COLUMNS,
    *JOINT_COLUMNS,
    "blank",
    "png_crc32",
]

FRAME_NAME_RE = re.compile(r"^frame_(\d{6,})\.png$")
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_PNG_IEND = b"\x00\x00\x00\x00IEND\xaeB`\x82"


def frame_name(index: int) -> str:
    """File name of frame ``index`` (``frame_000000.png``)."""
    return f"frame_{index:06d}.png"


def write_json_atomic(path: Path, obj: Any) -> None:
    """Writes JSON to a temp file in the same folder, fsyncs it, then ``os.replace``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump(obj, fh, indent=2, sort_keys=True)
        fh.write("\n")
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def read_meta(folder: Path) -> dict:
    """The folder's meta.json as a dict.

    Raises:
        DatasetError: missing or not a JSON object.
    """
    path = Path(folder) / META_FILE
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DatasetError(f"{path}: missing; is {folder} a servonet dataset folder?") from None
    except json.JSONDecodeError as exc:
        raise DatasetError(f"{path}: not valid JSON ({exc}); recollect or restore the file") from None
    if not isinstance(meta, dict):
        raise DatasetError(f"{path}: expected a JSON object, got {type(meta).__name__}")
    return meta


def content_hash(folder: Path) -> str:
    """SHA-256 (first 16 hex digits) of the folder's labels.csv bytes.

    Each row carries its PNG's CRC-32, so this hashes the images too.
    """
    digest = hashlib.sha256()
    with open(Path(folder) / LABELS_FILE, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()[:16]


def png_header(path: Path) -> tuple[int, int, int, int, bool]:
    """Reads a PNG's IHDR and checks its last chunk without decoding.

    Returns:
        ``(height_px, width_px, bit_depth, color_type, ends_with_iend)``.

    Raises:
        DatasetError: not a PNG (bad signature or IHDR).
        OSError: the file cannot be read.
    """
    with open(path, "rb") as fh:
        head = fh.read(26)
        if len(head) < 26 or head[:8] != _PNG_SIGNATURE or head[12:16] != b"IHDR":
            raise DatasetError(f"{path}: not a PNG file (bad signature/IHDR)")
        width, height = struct.unpack(">II", head[16:24])
        fh.seek(0, os.SEEK_END)
        size = fh.tell()
        fh.seek(max(size - len(_PNG_IEND), 0))
        tail = fh.read()
    return height, width, head[24], head[25], tail == _PNG_IEND
