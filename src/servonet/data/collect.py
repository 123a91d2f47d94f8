"""Grid-scan collection (thesis §4.1.1 steps 3–6, §4.1.2), crash-safe and resumable.

Per trajectory of the plan (:func:`servonet.data.grid.make_plan`): MovePose to
the hover pose at z_a over the cell, place the die there (sim: the world
places it; real: the rig's operator step) or clear it for a blank trajectory,
MovePose back to the base pose, SetCartLinVel, MoveLin to the arrival pose,
and while it moves, every T_l on the rig's clock: read a frame, the TCP
velocity (GetRtCartVel), pose and joints; label = ``normalize_twist(v, η1, η2)``
(zero for blank trajectories). Only :func:`servonet.rig.open_rig` and the
Robot/Camera protocols are used, so the real robot plugs in unchanged.

Crash safety: frames/rows go through :class:`servonet.data.writer.FrameWriter`
(atomic PNG, then appended+flushed row). After each finished trajectory
``progress.json`` (trajectories done, frames done, labels.csv byte length) is
replaced atomically. Restarting with the same configuration first rolls the
folder back to that point — truncating labels.csv and deleting the
interrupted trajectory's PNGs and temp files — then redoes that trajectory.
A folder holding another configuration's dataset (or anything else) is
refused before anything is touched.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import logging
import os
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

import servonet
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
from servonet.data.grid import Trajectory, arrival_pose, make_plan
from servonet.data.writer import FrameWriter
from servonet.errors import DatasetError
from servonet.twist import normalize_twist

__all__ = ["collect", "collection_config", "config_differences"]

log = logging.getLogger(__name__)

# Keys that change how a collection runs, not what it collects.
_OPERATIONAL_KEYS = ("out", "progress", "writer_queue", "fsync_rows", "png_compression", "move_timeout_s")


def collection_config(cfg: DictConfig) -> dict:
    """The resolved config that defines a dataset's content (operational keys and hydra removed)."""
    plain = OmegaConf.to_container(cfg, resolve=True)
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
    return [f"{k}: {a.get(k, '<absent>')!r} -> {b.get(k, '<absent>')!r}" for k in sorted(set(a) | set(b))
            if a.get(k, "<absent>") != b.get(k, "<absent>")]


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
    """Truncates labels.csv and deletes PNGs/temp files past the last finished trajectory.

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
    return removed


def _meta(cfg: DictConfig, grid: GridConfig, rig, plan: list[Trajectory], config: dict) -> dict:
    world = rig.world
    intrinsics = world.intrinsics if world is not None else getattr(rig.camera, "intrinsics", None)
    return {
        "format_version": FORMAT_VERSION,
        "software_version": servonet.__version__,
        "created_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "kind": grid.kind,
        "image_hw": [int(v) for v in rig.camera.size_hw],
        "camera": {"size_hw": [int(v) for v in rig.camera.size_hw], "intrinsics": intrinsics},
        "grid": OmegaConf.to_container(cfg.grid, resolve=True),
        "seed": int(cfg.seed),
        "blank_fraction": float(cfg.blank_fraction),
        "die_yaw_deg": float(cfg.die_yaw_deg),
        "die_yaw_jitter_deg": float(cfg.die_yaw_jitter_deg),
        "randomize_world": bool(cfg.randomize_world),
        "world": "sim" if world is not None else "real",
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


def _run_trajectory(rig, cfg: DictConfig, grid: GridConfig, traj: Trajectory, writer: FrameWriter,
                    first_index: int, on_frame) -> tuple[int, dict | None]:
    """Thesis steps 3–6 for one trajectory. Returns (frames written, world randomization or None)."""
    robot, clock = rig.robot, rig.clock
    base = np.asarray(grid.base_pose, dtype=float)
    arrival = arrival_pose(grid, traj.cell_row, traj.cell_col)
    robot.move_pose(arrival)  # hover pose at z_a over the cell
    robot.wait_idle(cfg.move_timeout_s)
    if traj.blank:
        rig.clear_target()
    else:
        rig.place_target(traj.die_x_mm, traj.die_y_mm, traj.die_yaw_deg)
    randomization = None
    if cfg.randomize_world and rig.world is not None:
        randomization = rig.world.randomize(np.random.default_rng(traj.world_seed))
    robot.move_pose(base)
    robot.wait_idle(cfg.move_timeout_s)
    robot.set_cart_lin_vel(grid.speed_mm_s)
    robot.move_lin(arrival)
    t_start = clock.now()
    t_next = t_start + grid.log_period_s
    n = 0
    while True:
        clock.sleep(t_next - clock.now())
        t_next = max(t_next + grid.log_period_s, clock.now())  # a late tick (real rig) is not caught up
        if robot.is_idle():
            break
        if clock.now() - t_start > cfg.move_timeout_s:
            raise DatasetError(f"trajectory {traj.trajectory}: MoveLin did not finish within {cfg.move_timeout_s} s")
        frame = rig.camera.read()
        twist = np.asarray(robot.cart_vel(), dtype=float)
        pose = np.asarray(robot.pose(), dtype=float)
        q = np.asarray(robot.joints_deg(), dtype=float)
        label = np.zeros(6) if traj.blank else normalize_twist(twist, grid.eta_linear_mm_s, grid.eta_angular_deg_s)
        values = {f"v_task_{i + 1}": label[i] for i in range(6)}
        values.update(trajectory=traj.trajectory, cell_row=traj.cell_row, cell_col=traj.cell_col,
                      t_s=frame.t_s, blank=int(traj.blank))
        for names, vec in (
            (("tcp_x", "tcp_y", "tcp_z", "tcp_alpha", "tcp_beta", "tcp_gamma"), pose),
            (("vx_mm_s", "vy_mm_s", "vz_mm_s", "wx_deg_s", "wy_deg_s", "wz_deg_s"), twist),
            (tuple(f"q{i}_deg" for i in range(1, 7)), q),
        ):
            values.update(zip(names, vec))
        writer.put(first_index + n, frame.image, values)
        n += 1
        on_frame()
    if traj.blank:
        rig.clear_target()
    return n, randomization


def collect(cfg: DictConfig) -> Path:
    """Collects (or resumes, or confirms) the dataset ``cfg.out`` described by ``cfg``.

    Args:
        cfg: composed ``conf/collect.yaml`` (:class:`servonet.data.config.CollectConfig`).

    Returns:
        The dataset folder.

    Raises:
        DatasetError: ``out`` holds something else (nothing touched), or collection failed.
    """
    from servonet.rig import open_rig

    grid: GridConfig = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(GridConfig), cfg.grid))
    out = Path(cfg.out)
    config = collection_config(cfg)
    state, meta = _prepare(out, config)
    if state == "done":
        log.info("%s: already complete (%s frames); nothing to do", out, meta.get("n_frames"))
        return out
    plan = make_plan(grid, cfg.seed, cfg.die_yaw_deg, cfg.die_yaw_jitter_deg, cfg.blank_fraction)
    with open_rig(OmegaConf.create(OmegaConf.to_container(cfg, resolve=True))) as rig:
        if state == "fresh":
            out.mkdir(parents=True, exist_ok=True)
            meta = _meta(cfg, grid, rig, plan, config)
            write_json_atomic(out / META_FILE, meta)
            progress = _read_progress(out)
        else:
            progress = _read_progress(out)
            removed = _rollback(out, progress)
            log.info("%s: resuming at trajectory %d/%d (removed %d partial files)",
                     out, progress["trajectories_done"], len(plan), removed)
        rig.robot.activate_and_home()
        done = int(progress["trajectories_done"])
        est = [_expected_frames(grid, t) for t in plan]
        columns = (TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                   TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn())
        with FrameWriter(out, cfg.png_compression, cfg.fsync_rows, cfg.writer_queue) as writer, \
                Progress(*columns, disable=not cfg.progress) as bar:
            cells = bar.add_task("trajectories", total=len(plan), completed=done)
            frames = bar.add_task("frames (est.)", total=sum(est), completed=sum(est[:done]))
            for traj in plan[done:]:
                n, randomization = _run_trajectory(
                    rig, cfg, grid, traj, writer, int(progress["frames_done"]),
                    lambda: bar.advance(frames),
                )
                writer.drain()
                progress["trajectories_done"] = traj.trajectory + 1
                progress["frames_done"] = int(progress["frames_done"]) + n
                progress["labels_bytes"] = (out / LABELS_FILE).stat().st_size
                progress["trajectories"].append({"trajectory": traj.trajectory, "n_frames": n,
                                                 "randomization": randomization})
                write_json_atomic(out / PROGRESS_FILE, progress)
                bar.update(cells, completed=traj.trajectory + 1)
                bar.update(frames, completed=sum(est[: traj.trajectory + 1]))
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
