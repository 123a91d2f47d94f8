"""Validation of a dataset folder (``servonet-data check``); never modifies anything.

:func:`check_dataset` returns every problem found, one :class:`Problem` per
fault, each naming the file and (where there is one) the labels.csv line
(line 1 is the header, the first frame's row is line 2).
:func:`load_dataset` is what training uses: the same checks (PNG headers and
tails only, unless ``decode``) and the parsed table, or a DatasetError listing
the problems.
"""

from __future__ import annotations

import csv
import json
import math
import zlib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from servonet.data.format import (
    FLOAT_COLUMNS,
    FRAME_NAME_RE,
    FRAMES_DIR,
    HEADER,
    INT_COLUMNS,
    LABEL_COLUMNS,
    LABELS_FILE,
    META_FILE,
    PROGRESS_FILE,
    content_hash,
    png_header,
    read_meta,
)
from servonet.data.image import decode_png
from servonet.errors import DatasetError

__all__ = ["Problem", "LabelTable", "check_dataset", "load_dataset", "UNIT_TOL"]

UNIT_TOL = 1e-3
"""Tolerance on each label part's norm being 1 (or 0)."""

_MAX_LISTED = 20


@dataclass(frozen=True)
class Problem:
    """One fault: the file, the labels.csv line (or None) and what is wrong."""

    file: Path
    line: int | None
    message: str

    def __str__(self) -> str:
        where = f"{self.file}" if self.line is None else f"{self.file} (labels.csv line {self.line})"
        return f"{where}: {self.message}"


@dataclass
class LabelTable:
    """labels.csv parsed into arrays (rows in file order).

    Attributes:
        names: (N,) image file names.
        lines: (N,) labels.csv line numbers.
        labels: (N, 6) float32 normalized twists.
        ints: column -> (N,) int64 for INT_COLUMNS.
        floats: column -> (N,) float64 for FLOAT_COLUMNS.
    """

    names: list[str]
    lines: np.ndarray
    labels: np.ndarray
    ints: dict[str, np.ndarray] = field(default_factory=dict)
    floats: dict[str, np.ndarray] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.names)


def _parse_rows(folder: Path, problems: list[Problem]) -> LabelTable | None:
    path = folder / LABELS_FILE
    if not path.is_file():
        problems.append(Problem(path, None, "missing; the folder holds no labels"))
        return None
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        problems.append(Problem(path, None, "empty file (no header, no rows)"))
        return None
    header = rows[0]
    if header != HEADER:
        missing = [c for c in HEADER if c not in header]
        extra = [c for c in header if c not in HEADER]
        what = []
        if missing:
            what.append(f"missing column(s) {missing}")
        if extra:
            what.append(f"unexpected column(s) {extra}")
        if not what:
            what.append(f"columns out of order; expected {HEADER}")
        problems.append(Problem(path, 1, "bad header: " + "; ".join(what)))
        if missing:
            return None
    col = {name: header.index(name) for name in HEADER}
    body = rows[1:]
    if not body:
        problems.append(Problem(path, None, "no data rows after the header"))
        return None
    names, lines = [], []
    floats = {c: np.full(len(body), np.nan) for c in FLOAT_COLUMNS}
    ints = {c: np.zeros(len(body), np.int64) for c in INT_COLUMNS}
    first_line: dict[str, int] = {}
    for i, row in enumerate(body):
        line = i + 2
        lines.append(line)
        if len(row) != len(header):
            problems.append(Problem(path, line, f"{len(row)} fields, header has {len(header)}"))
            names.append("")
            continue
        name = row[col["image_filename"]]
        names.append(name)
        if not FRAME_NAME_RE.match(name):
            problems.append(Problem(path, line, f"image_filename {name!r} is not frame_NNNNNN.png"))
        elif name in first_line:
            problems.append(Problem(path, line, f"duplicate image_filename {name} (first on line {first_line[name]})"))
        else:
            first_line[name] = line
        for c in FLOAT_COLUMNS:
            text = row[col[c]]
            try:
                value = float(text)
            except ValueError:
                problems.append(Problem(path, line, f"{c}={text!r} is not a number"))
                continue
            if not math.isfinite(value):
                problems.append(Problem(path, line, f"{c}={text!r} is not finite"))
            floats[c][i] = value
        for c in INT_COLUMNS:
            text = row[col[c]]
            try:
                ints[c][i] = int(text)
            except ValueError:
                problems.append(Problem(path, line, f"{c}={text!r} is not an integer"))
    labels = np.stack([floats[c] for c in LABEL_COLUMNS], axis=1)
    for i, line in enumerate(lines):
        lab = labels[i]
        if not np.all(np.isfinite(lab)):
            continue
        for part, sl in (("linear", slice(0, 3)), ("angular", slice(3, 6))):
            norm = float(np.linalg.norm(lab[sl]))
            if norm > UNIT_TOL and abs(norm - 1.0) > UNIT_TOL:
                problems.append(
                    Problem(path, line, f"{part} label part has norm {norm:.6f}; must be 1 or 0 (±{UNIT_TOL})")
                )
        if ints["blank"][i] and np.any(lab != 0):
            problems.append(Problem(path, line, "blank frame (die absent) with a non-zero label"))
    return LabelTable(names, np.asarray(lines), labels.astype(np.float32), ints, floats)


def _check_image(
    frames: Path, name: str, line: int, crc: int, hw: tuple[int, int] | None, decode: bool
) -> list[Problem]:
    path = frames / name
    try:
        h, w, depth, color, complete = png_header(path)
    except FileNotFoundError:
        return [Problem(path, line, "missing image referenced by labels.csv")]
    except (OSError, DatasetError) as exc:
        return [Problem(path, line, f"unreadable: {exc}")]
    out = []
    if not complete:
        out.append(Problem(path, line, "truncated PNG (no IEND chunk at the end)"))
    if (depth, color) != (8, 2):
        out.append(Problem(path, line, f"bit depth {depth}, colour type {color}; expected 8-bit RGB (2)"))
    if hw is not None and (h, w) != hw:
        out.append(Problem(path, line, f"image is {h}x{w} (HxW), meta.json says {hw[0]}x{hw[1]}"))
    if decode and not out:
        data = path.read_bytes()
        if zlib.crc32(data) != crc:
            out.append(Problem(path, line, f"CRC-32 {zlib.crc32(data)} differs from png_crc32={crc} in labels.csv"))
        try:
            img = decode_png(data, str(path))
            if hw is not None and img.shape[:2] != hw:
                out.append(Problem(path, line, f"decodes to {img.shape[:2]}, meta.json says {hw}"))
        except DatasetError as exc:
            out.append(Problem(path, line, str(exc).split(": ", 1)[-1]))
    return out


def _progress_summary(folder: Path, meta: dict) -> str:
    try:
        progress = json.loads((folder / PROGRESS_FILE).read_text(encoding="utf-8"))
        done = progress.get("trajectories_done", "?")
    except (OSError, ValueError, AttributeError):
        done = 0
    return f"{done} of {len(meta.get('trajectories', [])) or '?'} trajectories done"


def _check(folder: Path, decode: bool, workers: int) -> tuple[dict | None, LabelTable | None, list[Problem]]:
    folder = Path(folder)
    problems: list[Problem] = []
    if not folder.is_dir():
        return None, None, [Problem(folder, None, "not a folder")]
    meta = None
    hw = None
    try:
        meta = read_meta(folder)
    except DatasetError as exc:
        problems.append(Problem(folder / META_FILE, None, str(exc).split(": ", 1)[-1]))
    if meta is not None:
        try:
            hw = (int(meta["image_hw"][0]), int(meta["image_hw"][1]))
        except (KeyError, TypeError, ValueError, IndexError):
            problems.append(Problem(folder / META_FILE, None, "image_hw missing or not [H, W]"))
        if not meta.get("complete", False):
            done = _progress_summary(folder, meta)
            problems.append(
                Problem(
                    folder / META_FILE,
                    None,
                    f"collection incomplete ({done}); rerun the same servonet-collect command to resume",
                )
            )
    table = _parse_rows(folder, problems)
    if meta is not None and meta.get("content_hash") and (folder / LABELS_FILE).is_file():
        actual = content_hash(folder)
        if actual != meta["content_hash"]:
            problems.append(
                Problem(
                    folder / LABELS_FILE,
                    None,
                    f"content hash {actual} differs from meta.json content_hash {meta['content_hash']}: "
                    "labels.csv was changed after collection",
                )
            )
    frames = folder / FRAMES_DIR
    if not frames.is_dir():
        problems.append(Problem(frames, None, "missing frames folder"))
        return meta, table, problems
    if table is not None:
        jobs = [
            (frames, n, int(line), int(crc), hw, decode)
            for n, line, crc in zip(table.names, table.lines, table.ints["png_crc32"], strict=True)
            if FRAME_NAME_RE.match(n)
        ]
        with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
            for found in pool.map(lambda a: _check_image(*a), jobs):
                problems.extend(found)
    if table is None:  # labels unusable: orphans cannot be told apart
        return meta, table, problems
    referenced = set(table.names)
    for entry in sorted(frames.iterdir()):
        if entry.name not in referenced:
            problems.append(Problem(entry, None, "orphan file in frames/ (no labels.csv row references it)"))
    return meta, table, problems


def check_dataset(folder: Path, decode: bool = True, workers: int = 2) -> list[Problem]:
    """Every problem of a dataset folder (empty list = clean). Reads only.

    Args:
        folder: dataset folder.
        decode: also decode every PNG and compare its CRC-32 with the row's.
        workers: threads reading/decoding PNGs.
    """
    return _check(Path(folder), decode, workers)[2]


def load_dataset(folder: Path, decode: bool = False, workers: int = 2) -> tuple[dict, LabelTable]:
    """meta.json and the parsed labels of a clean dataset folder.

    Raises:
        DatasetError: listing the problems (as ``servonet-data check`` prints them).
    """
    meta, table, problems = _check(Path(folder), decode, workers)
    if problems:
        listed = "\n".join(str(p) for p in problems[:_MAX_LISTED])
        more = f"\n... and {len(problems) - _MAX_LISTED} more" if len(problems) > _MAX_LISTED else ""
        raise DatasetError(
            f"dataset {folder} has {len(problems)} problem(s); run `servonet-data check {folder}`:\n{listed}{more}"
        )
    assert meta is not None and table is not None
    return meta, table
