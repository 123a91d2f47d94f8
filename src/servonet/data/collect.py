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
import logging
import shutil
import uuid
from collections.abc import Callable
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf
from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn, TimeRemainingColumn

import servonet
from servonet.config_utils import as_schema
from servonet.data.config import GridConfig
from servonet.data.format import (
    FORMAT_VERSION,
    LABELS_FILE,
    META_FILE,
    PROGRESS_FILE,
    content_hash,
    write_json_atomic,
)
from servonet.data.grid import Trajectory, grid_targets, make_plan, start_pose, trajectory_arrival
from servonet.data.guard import confirm_complete, folder_lock
from servonet.data.image import PNG_FILTERS
from servonet.data.recorders import open_recorder, resolve_workers, simulated_rig
from servonet.data.resume import (
    STAGING_DIR,
    collection_config,
    fingerprint,
    prepare,
    read_progress,
    rollback,
)
from servonet.data.writer import commit_stage
from servonet.errors import ConfigError
from servonet.progress import open_progress
from servonet.workspace import WorkspaceConfig, check_arrival_height, check_targets, table_floor

__all__ = ["collect", "plan_of"]

log = logging.getLogger(__name__)


def _variation_factors(cfg: DictConfig) -> list[str]:
    """The world factors drawn per trajectory (sim), from ``world.randomize``."""
    from servonet.sim.variation_config import RandomizeConfig

    node = OmegaConf.select(cfg, "world.randomize", default=None)
    return [] if node is None else list(as_schema(node, RandomizeConfig).enabled_factors())


def _drawn_die_yaw(cfg: DictConfig) -> Callable[[int], float] | None:
    """``world_seed -> deg`` the simulated world adds to every die placement (its die factor), or None."""
    from servonet.sim.variation import draw_variation
    from servonet.sim.world_config import WorldConfig

    node = OmegaConf.select(cfg, "world", default=None)
    if node is None or not simulated_rig(cfg):
        return None  # a real rig: the operator places the die at the plan's yaw
    world = as_schema(node, WorldConfig)
    if not world.randomize.die.enabled:
        return None

    def drawn(seed: int) -> float:
        die = draw_variation(world.randomize, seed, world.die.size_mm).die
        return 0.0 if die is None else float(die.yaw_deg)

    return drawn


def plan_of(cfg: DictConfig, grid: GridConfig) -> list[Trajectory]:
    """The collection plan of ``cfg`` (with rotation: the arrival yaws of the dice as the world lays them)."""
    drawn = _drawn_die_yaw(cfg) if grid.yaw_range_deg > 0 else None
    return make_plan(
        grid, cfg.seed, cfg.die_yaw_deg, cfg.die_yaw_jitter_deg, cfg.blank_fraction, drawn, cfg.die_xy_jitter_mm
    )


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
        "die_xy_jitter_mm": float(cfg.die_xy_jitter_mm),
        "variation_factors": _variation_factors(cfg),
        "world": rig_description["world"],
        "trajectories": [t.as_dict() for t in plan],
        "config": config,
        "config_fingerprint": fingerprint(config),
        "complete": False,
    }


def _expected_frames(grid: GridConfig, traj: Trajectory) -> int:
    """Rough frame count of one approach (path length / speed / T_l), for the progress bar."""
    start = start_pose(grid, traj.start_yaw_deg)[:3]
    end = trajectory_arrival(grid, traj)[:3]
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
    plan = plan_of(cfg, grid)  # every pose of it checked before anything moves (with rotation: each yaw)
    log.info("%s", check_targets(grid_targets(grid, table_floor(workspace), plan), workspace).describe())
    if cfg.png_filter not in PNG_FILTERS:
        raise ConfigError(f"png_filter={cfg.png_filter!r}: choose one of {sorted(PNG_FILTERS)}")
    out = Path(cfg.out)
    with folder_lock(out):
        return _collect(cfg, grid, out, plan)


def _collect(cfg: DictConfig, grid: GridConfig, out: Path, plan: list[Trajectory]) -> Path:
    """:func:`collect` once ``out`` is locked."""
    config = collection_config(cfg)
    state, meta = prepare(out, config)
    if state == "done":
        assert meta is not None  # _prepare returns the meta.json of a complete folder
        confirm_complete(out)
        log.info("%s: already complete (%s frames, every file checked); nothing to do", out, meta.get("n_frames"))
        return out
    progress = read_progress(out)
    if state == "resume":
        removed = rollback(out, progress)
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
                    {"trajectory": rec.trajectory.trajectory, "n_frames": n, "variation": rec.variation}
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
        world_variation=[t["variation"] for t in progress["trajectories"]],
        content_hash=content_hash(out),
    )
    write_json_atomic(out / META_FILE, meta)
    log.info("%s: complete, %d frames, content hash %s", out, meta["n_frames"], meta["content_hash"])
    return out
