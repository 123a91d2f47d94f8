"""Grid-scan geometry and the collection plan (thesis §4.1.1–4.1.2, §6.1–6.2).

Cell ``(r, c)`` — row ``r`` along base x, column ``c`` along base y, both from
0 — has its centre at::

    x_mm = center_x_mm + (r - (rows - 1) / 2) * step_mm
    y_mm = center_y_mm + (c - (cols - 1) / 2) * step_mm

so the ``rows * step_mm`` × ``cols * step_mm`` region is centred on
``(center_x_mm, center_y_mm)``. Coarse: 4 × 13 cells, Δ = 10 mm around
(255, 0) -> x ∈ {240, 250, 260, 270}, y ∈ {-60, …, 60}. Refine: 10 × 10, Δ = 1 mm
-> x ∈ {250.5, …, 259.5}, y ∈ {-4.5, …, 4.5}. Scan-line order (§4.1.2): down
a column (rows 0 … rows-1), then the next column. The hover and arrival pose
of a cell is its centre at ``z_arrival_mm`` with the base pose's orientation;
the die is placed there (under the gripper, as the operator does).

Blank trajectories (ch. 7, die absent, zero label) follow the grid's, over
cells drawn with the plan's seed.

:func:`grid_targets` lists every pose a collection sends the arm to (each
cell's hover pose, the base pose, the MoveLin from the base pose to each
arrival) for :func:`servonet.workspace.check_targets`, before anything moves.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from servonet.data.config import GridConfig
from servonet.errors import ConfigError
from servonet.workspace import Floor, Target

__all__ = ["Trajectory", "arrival_pose", "cell_center_mm", "cell_targets", "grid_targets", "make_plan"]


@dataclass(frozen=True)
class Trajectory:
    """One approach of the plan.

    Attributes:
        trajectory: index in the plan (0, 1, ...).
        cell_row, cell_col: grid cell.
        blank: die absent, labels zero.
        die_x_mm, die_y_mm, die_yaw_deg: die placement (the cell centre, yaw with jitter).
        world_seed: seed of this trajectory's world randomization.
    """

    trajectory: int
    cell_row: int
    cell_col: int
    blank: bool
    die_x_mm: float
    die_y_mm: float
    die_yaw_deg: float
    world_seed: int

    def as_dict(self) -> dict:
        """Plain-typed dict (for meta.json)."""
        return asdict(self)


def cell_center_mm(grid: GridConfig, row: int, col: int) -> tuple[float, float]:
    """``(x_mm, y_mm)`` of cell ``(row, col)`` (formula in the module docstring)."""
    x = grid.center_x_mm + (row - (grid.rows - 1) / 2.0) * grid.step_mm
    y = grid.center_y_mm + (col - (grid.cols - 1) / 2.0) * grid.step_mm
    return float(x), float(y)


def arrival_pose(grid: GridConfig, row: int, col: int) -> np.ndarray:
    """(6,) hover/arrival pose of a cell: its centre at z_a, the base pose's orientation (mm, deg)."""
    x, y = cell_center_mm(grid, row, col)
    base = np.asarray(grid.base_pose, dtype=float)
    return np.array([x, y, grid.z_arrival_mm, *base[3:]], dtype=float)


def cell_targets(grid: GridConfig, row: int, col: int, floor: Floor | None) -> list[Target]:
    """What one trajectory sends the arm to, all above ``floor``.

    The cell's hover pose (MovePose), the base pose (MovePose) and the arrival reached along the
    MoveLin from the base pose.
    """
    label = f"{grid.kind} grid cell ({row}, {col})"
    arrival = tuple(arrival_pose(grid, row, col))
    base = tuple(float(v) for v in grid.base_pose)
    return [
        Target(f"{label} hover", arrival, floor=floor),
        Target(f"{grid.kind} grid base pose", base, floor=floor),
        Target(f"{label} arrival", arrival, approach_from=base, floor=floor),
    ]


def grid_targets(grid: GridConfig, floor: Floor | None) -> list[Target]:
    """:func:`cell_targets` of every cell (blank trajectories reuse the cells)."""
    return [t for c in range(grid.cols) for r in range(grid.rows) for t in cell_targets(grid, r, c, floor)]


def make_plan(
    grid: GridConfig,
    seed: int,
    die_yaw_deg: float,
    die_yaw_jitter_deg: float,
    blank_fraction: float,
) -> list[Trajectory]:
    """Every trajectory of a collection, in collection order (deterministic in ``seed``).

    Args:
        grid: the scan.
        seed: seed of yaw jitter, blank cells and world seeds.
        die_yaw_deg: nominal die yaw, deg.
        die_yaw_jitter_deg: half-width of the uniform yaw jitter, deg.
        blank_fraction: extra blank trajectories per grid cell (rounded to a count).

    Raises:
        ConfigError: non-positive rows/cols/step or a blank fraction outside [0, 1].
    """
    if grid.rows < 1 or grid.cols < 1 or grid.step_mm <= 0:
        raise ConfigError(f"grid rows={grid.rows}, cols={grid.cols}, step_mm={grid.step_mm}: all must be > 0")
    if not 0.0 <= blank_fraction <= 1.0:
        raise ConfigError(f"blank_fraction={blank_fraction}: must be in [0, 1]")
    rng = np.random.default_rng(seed)
    cells = [(r, c) for c in range(grid.cols) for r in range(grid.rows)]
    n_blank = round(blank_fraction * len(cells))
    blank_cells = [cells[i] for i in rng.choice(len(cells), size=n_blank, replace=n_blank > len(cells))]
    plan = []
    for k, ((r, c), blank) in enumerate([(rc, False) for rc in cells] + [(rc, True) for rc in blank_cells]):
        x, y = cell_center_mm(grid, r, c)
        yaw = die_yaw_deg + float(rng.uniform(-die_yaw_jitter_deg, die_yaw_jitter_deg))
        plan.append(Trajectory(k, r, c, blank, x, y, yaw, int(rng.integers(2**31 - 1))))
    return plan
