"""What a collection folder holds between runs: its content config, progress, resume or refusal.

A dataset is defined by its collection config (:func:`collection_config`:
everything but the operational keys); ``meta.json`` keeps it with its
fingerprint. :func:`prepare` decides fresh / resume / done and refuses a
folder of another configuration (naming the differences) before anything is
touched; :func:`rollback` brings an interrupted folder back to its last
committed trajectory (:mod:`servonet.data.guard` checks a complete one on its files).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from pathlib import Path
from typing import Any, cast

from omegaconf import DictConfig, OmegaConf

from servonet.config_utils import flatten
from servonet.data.format import FRAME_NAME_RE, FRAMES_DIR, LABELS_FILE, META_FILE, PROGRESS_FILE, read_meta
from servonet.errors import DatasetError

__all__ = [
    "STAGING_DIR",
    "collection_config",
    "config_differences",
    "fingerprint",
    "prepare",
    "read_progress",
    "rollback",
]

# Keys that change how a collection runs, not what it collects.
_OPERATIONAL_KEYS = (
    "out",
    "progress",
    "writer_queue",
    "fsync",
    "png_compression",
    "png_filter",
    "workers",
    "move_timeout_s",
    "workspace",  # what the plan is checked against; it does not change what is collected
)
STAGING_DIR = ".staging"


def collection_config(cfg: DictConfig) -> dict:
    """The resolved config that defines a dataset's content (operational keys and hydra removed).

    ``grid.yaw_range_deg`` at 0 (no rotation, the scans from before issue 12) and
    ``die_xy_jitter_mm`` at 0 (dice at the cell centres, the scans from before it) are left out, so a
    folder collected before the key existed keeps its fingerprint and resumes or confirms.
    """
    plain = cast(dict[str, Any], OmegaConf.to_container(cfg, resolve=True))
    for key in (*_OPERATIONAL_KEYS, "hydra"):
        plain.pop(key, None)
    grid = plain.get("grid")
    if isinstance(grid, dict) and grid.get("yaw_range_deg", None) == 0:
        grid.pop("yaw_range_deg")
    if plain.get("die_xy_jitter_mm", None) == 0:
        plain.pop("die_xy_jitter_mm")
    return json.loads(json.dumps(plain))


def config_differences(old: dict, new: dict) -> list[str]:
    """``key: old -> new`` for every leaf that differs between two configs."""
    a, b = flatten(old), flatten(new)
    return [
        f"{k}: {a.get(k, '<absent>')!r} -> {b.get(k, '<absent>')!r}"
        for k in sorted(set(a) | set(b))
        if a.get(k, "<absent>") != b.get(k, "<absent>")
    ]


def fingerprint(config: dict) -> str:
    """Short SHA-256 of a collection config (meta.json ``config_fingerprint``)."""
    return hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()[:16]


def read_progress(out: Path) -> dict:
    """``progress.json`` of a folder (zeros when absent)."""
    path = out / PROGRESS_FILE
    if not path.exists():
        return {"trajectories_done": 0, "frames_done": 0, "labels_bytes": 0, "trajectories": []}
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise DatasetError(f"{path}: not valid JSON ({exc}); the folder cannot be resumed") from None


def prepare(out: Path, config: dict) -> tuple[str, dict | None]:
    """Decides fresh / resume / done for ``out``; raises before touching anything if foreign.

    Returns:
        ``("fresh" | "resume" | "done", meta or None)``.
    """
    if not out.exists() or (out.is_dir() and not any(out.iterdir())):
        return "fresh", None
    if not out.is_dir():
        raise DatasetError(f"out={out} exists and is not a folder; choose another out")
    if not (out / META_FILE).exists():
        raise DatasetError(
            f"out={out} is not empty and has no {META_FILE}: not a servonet dataset; nothing was touched. "
            "Choose an empty or new folder."
        )
    meta = read_meta(out)
    if meta.get("config_fingerprint") != fingerprint(config):
        diffs = config_differences(meta.get("config", {}), config)
        raise DatasetError(
            f"out={out} holds a dataset of another configuration; nothing was touched. "
            f"Differences (existing -> requested): {'; '.join(diffs) or 'format/fingerprint'}. "
            "Use another out, or rerun with the original settings to resume."
        )
    return ("done" if meta.get("complete") else "resume"), meta


def rollback(out: Path, progress: dict) -> int:
    """Truncates labels.csv, deletes PNGs/temp files past the last committed trajectory and the stages.

    Returns:
        Number of files removed.
    """
    labels = out / LABELS_FILE
    keep = int(progress["labels_bytes"])
    if labels.exists() and labels.stat().st_size > keep:
        with open(labels, "r+b") as fh:
            fh.truncate(keep)
            fh.flush()
            os.fsync(fh.fileno())
    removed = 0
    frames = out / FRAMES_DIR
    if frames.is_dir():
        for entry in frames.iterdir():
            m = FRAME_NAME_RE.match(entry.name)
            stale_tmp = entry.name.startswith(".frame_") and entry.name.endswith(".tmp")
            if stale_tmp or (m and int(m.group(1)) >= int(progress["frames_done"])):
                entry.unlink()
                removed += 1
    staging = out / STAGING_DIR
    if staging.exists():
        removed += sum(1 for p in staging.rglob("*") if p.is_file())
        shutil.rmtree(staging)
    return removed
