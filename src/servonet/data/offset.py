"""The offset head's label (issue 12), computed from what a dataset folder already stores.

Every trajectory ends at its arrival (hover) pose, which meta.json's ``grid`` fixes
(:func:`servonet.data.grid.arrival_pose`) over the trajectory's die (meta.json
``trajectories[k].die_x_mm / die_y_mm``: its cell's centre, or jittered about it with
``die_xy_jitter_mm``; absent: the cell's centre) with its arrival yaw (``arrival_yaw_deg``;
absent, before collection with rotation: 0), and every row records the measured TCP pose. The
label of a row is the offset from that pose to the arrival pose, base frame:
``[dx, dy, dz]`` (mm) and the rotation vector ``[rx, ry, rz]`` (deg) of
``R_arrival · R_tcpᵀ``; blank rows (die absent) are zero, like their direction labels.
No collection-time column is needed, so datasets collected before issue 12 train the offset
head too; a folder whose meta.json lacks the grid is refused with a DatasetError naming it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from servonet.data.check import LabelTable
from servonet.data.config import GridConfig
from servonet.data.format import META_FILE, POSE_COLUMNS
from servonet.data.grid import arrival_pose
from servonet.errors import ConfigError, DatasetError
from servonet.kinematics import euler_xyz_to_matrix, rotation_vector_deg

__all__ = ["grid_of", "offset_labels", "rotation_vector_deg"]


def grid_of(meta: Mapping[str, Any], folder: Path) -> GridConfig:
    """The scan a dataset was collected with (meta.json ``grid``).

    Raises:
        DatasetError: meta.json has no complete ``grid`` entry (naming the file and what is missing).
    """
    grid = meta.get("grid")
    optional = {"yaw_range_deg": 0.0}  # keys added later: the value a folder from before them was collected with
    if isinstance(grid, Mapping):
        grid = {**optional, **grid}
    names = [f.name for f in fields(GridConfig)]
    missing = [n for n in names if not isinstance(grid, Mapping) or n not in grid]
    if missing:
        raise DatasetError(
            f"{Path(folder) / META_FILE}: no grid {missing} recorded, so the arrival pose of its trajectories "
            "(the offset head's label) is unknown; recollect it with servonet-collect or train model.head=direction"
        )
    assert isinstance(grid, Mapping)
    try:
        return GridConfig(**{n: grid[n] for n in names})
    except (ConfigError, TypeError) as exc:
        raise DatasetError(f"{Path(folder) / META_FILE}: grid {dict(grid)} is not a valid scan ({exc})") from None


def _arrivals(meta: Mapping[str, Any], table: LabelTable, folder: Path, grid: GridConfig) -> np.ndarray:
    """(N, 6) each row's arrival pose, mm and deg: over its trajectory's die, at its arrival yaw.

    From meta.json ``trajectories`` (the cell's centre and yaw 0 where a folder does not record them).
    """
    trajs = {int(t["trajectory"]): t for t in meta.get("trajectories") or [] if "trajectory" in t}
    index = table.ints["trajectory"]
    if not len(index):
        return np.zeros((0, 6))
    unknown = [int(k) for k in np.unique(index) if int(k) not in trajs] if trajs else []
    if unknown:
        raise DatasetError(f"{Path(folder) / META_FILE}: trajectories {unknown[:5]} of labels.csv are not in its plan")
    cells = zip(index, table.ints["cell_row"], table.ints["cell_col"], strict=True)
    poses = {}
    for k, r, c in {(int(k), int(r), int(c)) for k, r, c in cells}:
        t = trajs.get(k, {})
        xy = (float(t["die_x_mm"]), float(t["die_y_mm"])) if "die_x_mm" in t and "die_y_mm" in t else None
        poses[k] = arrival_pose(grid, r, c, float(t.get("arrival_yaw_deg", 0.0)), xy)
    return np.stack([poses[int(k)] for k in index])


def offset_labels(meta: Mapping[str, Any], table: LabelTable, folder: Path) -> np.ndarray:
    """(N, 6) offset labels of a folder's rows: ``[mm, mm, mm, deg, deg, deg]``, base frame.

    Args:
        meta: the folder's meta.json.
        table: its parsed labels.csv.
        folder: the folder (for messages).

    Raises:
        DatasetError: no grid in meta.json, or a row's cell outside it.
    """
    grid = grid_of(meta, folder)
    rows, cols = table.ints["cell_row"], table.ints["cell_col"]
    outside = np.flatnonzero((rows < 0) | (rows >= grid.rows) | (cols < 0) | (cols >= grid.cols))
    if outside.size:
        k = int(outside[0])
        raise DatasetError(
            f"{Path(folder)}/labels.csv line {int(table.lines[k])}: cell ({rows[k]}, {cols[k]}) is outside "
            f"the {grid.rows}x{grid.cols} grid of meta.json"
        )
    pose = np.stack([table.floats[c] for c in POSE_COLUMNS], axis=1)
    arrival = _arrivals(meta, table, folder, grid)
    r_arrival = np.stack([euler_xyz_to_matrix(a) for a in arrival[:, 3:]])
    r_tcp = np.stack([euler_xyz_to_matrix(p) for p in pose[:, 3:]])
    out = np.concatenate([arrival[:, :3] - pose[:, :3], rotation_vector_deg(r_arrival @ r_tcp.transpose(0, 2, 1))], 1)
    out[table.ints["blank"] != 0] = 0.0
    return out
