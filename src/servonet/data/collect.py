"""Grid-scan collection (thesis §4.1, §4.1.2): crash-safe, resumable, parallel on the sim.

The plan (:func:`servonet.data.grid.make_plan`) is recorded trajectory by
trajectory (:func:`servonet.data.record.record_trajectory`), by the rig in
this process or by a pool of simulated rigs (:mod:`servonet.data.recorders`,
``workers``). Each trajectory is recorded into its own stage folder under
``.staging/`` and committed strictly in plan order
(:func:`servonet.data.writer.commit_stage`: PNGs renamed to their
dataset-wide names, rows appended to labels.csv); then ``progress.json``
(trajectories done, frames done, labels.csv byte length) is replaced
atomically and the stage removed. Restarting with the same configuration
first rolls the folder back to that point — truncating labels.csv, deleting
PNGs past the last committed frame, temp files and every stage — then redoes
the interrupted trajectories. A folder holding another configuration's
dataset (or anything else) is refused before anything is touched.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import logging
import os
import shutil
import uuid
from pathlib import Path
from typing import Any, cast

import numpy as np
from omegaconf import DictConfig, OmegaConf
from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn, TimeRemainingColumn

import servonet
from servonet.config_utils import as_schema
from servonet.data.config import GridConfig
from servonet.data.format import (
    FORMAT_VERSION,
    FRAME_NAME_RE,
    FRAMES_DIR,
    LABELS_FILE,
    META_FILE,
    PROGRESS_FILE,
    content_hash,
    read_meta,
    write_json_atomic,
)
from servonet.data.grid import Trajectory, arrival_pose, grid_targets, make_plan
from servonet.data.guard import confirm_complete, folder_lock
from servonet.data.image import PNG_FILTERS
from servonet.data.recorders import open_recorder, resolve_workers
from servonet.data.writer import commit_stage
from servonet.errors import ConfigError, DatasetError
from servonet.progress import open_progress
from servonet.workspace import WorkspaceConfig, check_arrival_height, check_targets, table_floor

__all__ = ["collect", "collection_config", "config_differences"]

log = logging.getLogger(__name__)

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
    """The resolved config that defines a dataset's content (operational keys and hydra removed)."""
    plain = cast(dict[str, Any], OmegaConf.to_container(cfg, resolve=True))
    for key in (*_OPERATIONAL_KEYS, "hydra"):
        plain.pop(key, None)
    return json.loads(json.dumps(plain))


def _flatten(d: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(d, dict):
        out: dict[str, Any] = {}
        for k, v in d.items():
            out.update(_flatten(v, f"{prefix}{k}."))
        return out
    return {prefix[:-1]: d}


def config_differences(old: dict, new: dict) -> list[str]:
    """``key: old -> new`` for every leaf that differs between two configs."""
    a, b = _flatten(old), _flatten(new)
    return [
        f"{k}: {a.get(k, '<absent>')!r} -> {b.get(k, '<absent>')!r}"
        for k in sorted(set(a) | set(b))
        if a.get(k, "<absent>") != b.get(k, "<absent>")
    ]


def _fingerprint(config: dict) -> str:
    return hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()[:16]


def _read_progress(out: Path) -> dict:
    path = out / PROGRESS_FILE
    if not path.exists():
        return {"trajectories_done": 0, "frames_done": 0, "labels_bytes": 0, "trajectories": []}
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise DatasetError(f"{path}: not valid JSON ({exc}); the folder cannot be resumed") from None


def _prepare(out: Path, config: dict) -> tuple[str, dict | None]:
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
    if meta.get("config_fingerprint") != _fingerprint(config):
        diffs = config_differences(meta.get("config", {}), config)
        raise DatasetError(
            f"out={out} holds a dataset of another configuration; nothing was touched. "
            f"Differences (existing -> requested): {'; '.join(diffs) or 'format/fingerprint'}. "
            "Use another out, or rerun with the original settings to resume."
        )
    return ("done" if meta.get("complete") else "resume"), meta


def _rollback(out: Path, progress: dict) -> int:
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


def _meta(cfg: DictConfig, grid: GridConfig, rig_description: dict, plan: list[Trajectory], config: dict) -> dict:
    return {
        "format_version": FORMAT_VERSION,
        "software_version": servonet.__version__,
        "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "kind": grid.kind,
        "image_hw": rig_description["image_hw"],
        "camera": rig_description["camera"],
        "grid": OmegaConf.to_container(cfg.grid, resolve=True),
        "seed": int(cfg.seed),
        "blank_fraction": float(cfg.blank_fraction),
        "die_yaw_deg": float(cfg.die_yaw_deg),
        "die_yaw_jitter_deg": float(cfg.die_yaw_jitter_deg),
        "randomize_world": bool(cfg.randomize_world),
        "world": rig_description["world"],
        "trajectories": [t.as_dict() for t in plan],
        "config": config,
        "config_fingerprint": _fingerprint(config),
        "complete": False,
    }


def _expected_frames(grid: GridConfig, traj: Trajectory) -> int:
    """Rough frame count of one approach (path length / speed / T_l), for the progress bar."""
    start = np.asarray(grid.base_pose[:3], dtype=float)
    end = arrival_pose(grid, traj.cell_row, traj.cell_col)[:3]
    return int(np.linalg.norm(end - start) / grid.speed_mm_s / grid.log_period_s)


def collect(cfg: DictConfig) -> Path:
    """Collects (or resumes, or confirms) the dataset ``cfg.out`` described by ``cfg``.

    Args:
        cfg: composed ``conf/collect.yaml`` (:class:`servonet.data.config.CollectConfig`).

    Returns:
        The dataset folder.

    Raises:
        DatasetError: ``out`` holds something else (nothing touched), another collection is
            writing it, a complete dataset there lost or changed files, or collection failed.
        ReachabilityError: a cell's hover or arrival pose, the base pose or a MoveLin between
            them is outside the workspace (nothing touched, nothing moved).
    """
    grid: GridConfig = as_schema(cfg.grid, GridConfig)
    workspace: WorkspaceConfig = as_schema(cfg.workspace, WorkspaceConfig)
    check_arrival_height(grid.z_arrival_mm, workspace, key="grid.z_arrival_mm")
    log.info("%s", check_targets(grid_targets(grid, table_floor(workspace)), workspace).describe())
    if cfg.png_filter not in PNG_FILTERS:
        raise ConfigError(f"png_filter={cfg.png_filter!r}: choose one of {sorted(PNG_FILTERS)}")
    out = Path(cfg.out)
    with folder_lock(out):
        return _collect(cfg, grid, out)


def _collect(cfg: DictConfig, grid: GridConfig, out: Path) -> Path:
    """:func:`collect` once ``out`` is locked."""
    config = collection_config(cfg)
    state, meta = _prepare(out, config)
    if state == "done":
        assert meta is not None  # _prepare returns the meta.json of a complete folder
        confirm_complete(out)
        log.info("%s: already complete (%s frames, every file checked); nothing to do", out, meta.get("n_frames"))
        return out
    plan = make_plan(grid, cfg.seed, cfg.die_yaw_deg, cfg.die_yaw_jitter_deg, cfg.blank_fraction)
    progress = _read_progress(out)
    if state == "resume":
        removed = _rollback(out, progress)
        log.info(
            "%s: resuming at trajectory %d/%d (removed %d partial files)",
            out,
            progress["trajectories_done"],
            len(plan),
            removed,
        )
    done = int(progress["trajectories_done"])
    workers = resolve_workers(cfg, len(plan) - done)
    stages = out / STAGING_DIR / uuid.uuid4().hex[:12]  # a fresh name per run: an orphan cannot write here

    def stage_of(traj: Trajectory) -> Path:
        return stages / f"trajectory_{traj.trajectory:05d}"

    est = [_expected_frames(grid, t) for t in plan]
    columns = (
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
    )
    recorder = open_recorder(cfg, stage_of, workers)
    try:
        if state == "fresh":
            out.mkdir(parents=True, exist_ok=True)
            meta = _meta(cfg, grid, recorder.description, plan, config)
            write_json_atomic(out / META_FILE, meta)
        assert meta is not None  # fresh: written above; resume: the folder's meta.json, read by _prepare
        log.info("%s: recording %d trajectories with %d worker(s)", out, len(plan) - done, workers)
        with open_progress(*columns, enabled=bool(cfg.progress)) as bar:
            cells = bar.add_task("trajectories", total=len(plan), completed=done)
            start_frames = sum(est[:done])
            frames = bar.add_task("frames (est.)", total=sum(est), completed=start_frames)
            for rec in recorder.record(plan[done:], lambda n: bar.update(frames, completed=start_frames + n)):
                stage = stage_of(rec.trajectory)
                n = commit_stage(stage, out, int(progress["frames_done"]), cfg.fsync)
                progress["trajectories_done"] = rec.trajectory.trajectory + 1
                progress["frames_done"] = int(progress["frames_done"]) + n
                progress["labels_bytes"] = (out / LABELS_FILE).stat().st_size
                progress["trajectories"].append(
                    {"trajectory": rec.trajectory.trajectory, "n_frames": n, "randomization": rec.randomization}
                )
                write_json_atomic(out / PROGRESS_FILE, progress)
                shutil.rmtree(stage)
                bar.update(cells, completed=rec.trajectory.trajectory + 1)
    finally:
        recorder.close()
    shutil.rmtree(out / STAGING_DIR, ignore_errors=True)
    meta.update(
        complete=True,
        n_frames=int(progress["frames_done"]),
        trajectory_frames=[t["n_frames"] for t in progress["trajectories"]],
        world_randomization=[t["randomization"] for t in progress["trajectories"]],
        content_hash=content_hash(out),
    )
    write_json_atomic(out / META_FILE, meta)
    log.info("%s: complete, %d frames, content hash %s", out, meta["n_frames"], meta["content_hash"])
    return out
