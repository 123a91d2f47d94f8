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
of a trajectory is its die's position at ``z_arrival_mm`` with the base pose's orientation
turned by the trajectory's arrival yaw; the die is placed there (under the gripper, as the
operator does). The die lies at its cell's centre (the thesis), or, with
``die_xy_jitter_mm`` > 0, at a point drawn uniformly within that half-width of it, in x and y,
from a generator of its own (every other draw of the plan stays that of a scan without it).

Collection with rotation (``grid.yaw_range_deg`` > 0, issue 12): the arrival yaw makes the
fingers parallel to the die's faces, the die's yaw (the placement's plus what the world draws
for it, ``drawn_die_yaw``) folded into [-45, 45) about the base's vertical axis; the approach
starts at the base pose turned by ``arrival - turn``, ``turn`` uniform in ±yaw_range_deg, drawn
from a generator of its own (the blanks, yaw jitter and world seeds stay those of a scan without
rotation). Blank trajectories do not turn. Yaws are relative to the base pose's orientation.

Blank trajectories (ch. 7, die absent, zero label) follow the grid's, over
cells drawn with the plan's seed.

:func:`grid_targets` lists every pose a collection sends the arm to (each
cell's hover pose, the base pose, the MoveLin from the base pose to each
arrival) for :func:`servonet.workspace.check_targets`, before anything moves.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from servonet.data.config import GridConfig
from servonet.errors import ConfigError
from servonet.kinematics import fold_yaw_deg, yawed_pose
from servonet.workspace import Floor, Target

__all__ = [
    "DIE_SYMMETRY_DEG",
    "Trajectory",
    "arrival_pose",
    "cell_center_mm",
    "cell_targets",
    "grid_targets",
    "make_plan",
    "start_pose",
    "trajectory_arrival",
]

DIE_SYMMETRY_DEG = 90.0
"""The die's faces repeat every 90° of yaw: arrival is any of the four parallel orientations."""
_YAW_STREAM = 12  # the turn generator's second seed word (issue 12), apart from the plan's
_XY_STREAM = 13  # the die-position jitter's (issue 11)
_START_YAW_LIMIT_DEG = 45.0
"""The approach starts within this of the working orientation: at the coarse base pose the wrist
centre leaves the arm's reach beyond ~±65° of yaw (the TCP sits 55 mm off J6's axis)."""


@dataclass(frozen=True)
class Trajectory:
    """One approach of the plan.

    Attributes:
        trajectory: index in the plan (0, 1, ...).
        cell_row, cell_col: grid cell.
        blank: die absent, labels zero.
        die_x_mm, die_y_mm, die_yaw_deg: die placement (the cell centre or a point jittered
            about it; yaw with jitter), mm, deg; the hover/arrival pose is over it.
        world_seed: seed of this trajectory's world randomization.
        start_yaw_deg: the approach's start, the base pose turned by this about base z, deg.
        arrival_yaw_deg: the arrival (and hover) pose's turn about base z, deg: the die's yaw
            (with the world's draw) folded into [-45, 45); 0 without rotation.
    """

    trajectory: int
    cell_row: int
    cell_col: int
    blank: bool
    die_x_mm: float
    die_y_mm: float
    die_yaw_deg: float
    world_seed: int
    start_yaw_deg: float = 0.0
    arrival_yaw_deg: float = 0.0

    def as_dict(self) -> dict:
        """Plain-typed dict (for meta.json)."""
        return asdict(self)


def cell_center_mm(grid: GridConfig, row: int, col: int) -> tuple[float, float]:
    """``(x_mm, y_mm)`` of cell ``(row, col)`` (formula in the module docstring)."""
    x = grid.center_x_mm + (row - (grid.rows - 1) / 2.0) * grid.step_mm
    y = grid.center_y_mm + (col - (grid.cols - 1) / 2.0) * grid.step_mm
    return float(x), float(y)


def arrival_pose(
    grid: GridConfig, row: int, col: int, yaw_deg: float = 0.0, xy_mm: tuple[float, float] | None = None
) -> np.ndarray:
    """(6,) hover/arrival pose of a cell (mm, deg).

    At z_a over ``xy_mm`` (a trajectory's die, mm; None: the cell's centre), the base pose's
    orientation turned by ``yaw_deg`` about base z.
    """
    x, y = cell_center_mm(grid, row, col) if xy_mm is None else (float(xy_mm[0]), float(xy_mm[1]))
    base = np.asarray(grid.base_pose, dtype=float)
    return yawed_pose(np.array([x, y, grid.z_arrival_mm, *base[3:]], dtype=float), yaw_deg)


def trajectory_arrival(grid: GridConfig, traj: Trajectory) -> np.ndarray:
    """(6,) the hover/arrival pose of one trajectory: over its die, turned by its arrival yaw (mm, deg)."""
    return arrival_pose(grid, traj.cell_row, traj.cell_col, traj.arrival_yaw_deg, (traj.die_x_mm, traj.die_y_mm))


def start_pose(grid: GridConfig, yaw_deg: float = 0.0) -> np.ndarray:
    """(6,) the approach's start: the base pose turned by ``yaw_deg`` about base z (mm, deg)."""
    return yawed_pose(np.asarray(grid.base_pose, dtype=float), yaw_deg)


def cell_targets(
    grid: GridConfig,
    row: int,
    col: int,
    floor: Floor | None,
    start_yaw_deg: float = 0.0,
    arrival_yaw_deg: float = 0.0,
    xy_mm: tuple[float, float] | None = None,
) -> list[Target]:
    """What one trajectory sends the arm to, all above ``floor``.

    The hover pose over ``xy_mm`` (a trajectory's die, mm; None: the cell's centre; MovePose), the
    base pose (MovePose) and the arrival reached along the MoveLin from the base pose, each turned
    by its yaw (deg, about base z).
    """
    turned = f" at yaw {arrival_yaw_deg:.1f} deg" if arrival_yaw_deg else ""
    off_centre = "" if xy_mm is None else f" over [{xy_mm[0]:.1f}, {xy_mm[1]:.1f}]"
    label = f"{grid.kind} grid cell ({row}, {col}){off_centre}{turned}"
    arrival = tuple(float(v) for v in arrival_pose(grid, row, col, arrival_yaw_deg, xy_mm))
    base = tuple(float(v) for v in start_pose(grid, start_yaw_deg))
    base_label = f"{grid.kind} grid base pose" + (f" at yaw {start_yaw_deg:.1f} deg" if start_yaw_deg else "")
    return [
        Target(f"{label} hover", arrival, floor=floor),
        Target(base_label, base, floor=floor),
        Target(f"{label} arrival", arrival, approach_from=base, floor=floor),
    ]


def grid_targets(grid: GridConfig, floor: Floor | None, plan: Sequence[Trajectory] | None = None) -> list[Target]:
    """:func:`cell_targets` of every cell, or of every trajectory of ``plan``.

    Blank trajectories reuse the cells; with a plan, each target carries its trajectory's start
    and arrival yaws (collection with rotation) and its die's position (``die_xy_jitter_mm``).
    """
    if plan is None:
        return [t for c in range(grid.cols) for r in range(grid.rows) for t in cell_targets(grid, r, c, floor)]
    seen: dict[tuple, None] = {}
    for tr in plan:
        xy = _off_centre(grid, tr.cell_row, tr.cell_col, tr.die_x_mm, tr.die_y_mm)
        seen.setdefault((tr.cell_row, tr.cell_col, tr.start_yaw_deg, tr.arrival_yaw_deg, xy))
    return [t for r, c, y0, y1, xy in seen for t in cell_targets(grid, r, c, floor, y0, y1, xy)]


def _off_centre(grid: GridConfig, row: int, col: int, x_mm: float, y_mm: float) -> tuple[float, float] | None:
    """``(x_mm, y_mm)`` where it is not the cell's centre, else None (the labels of a scan without jitter)."""
    return None if (x_mm, y_mm) == cell_center_mm(grid, row, col) else (x_mm, y_mm)


def make_plan(
    grid: GridConfig,
    seed: int,
    die_yaw_deg: float,
    die_yaw_jitter_deg: float,
    blank_fraction: float,
    drawn_die_yaw: Callable[[int], float] | None = None,
    die_xy_jitter_mm: float = 0.0,
) -> list[Trajectory]:
    """Every trajectory of a collection, in collection order (deterministic in ``seed``).

    Args:
        grid: the scan.
        seed: seed of yaw jitter, blank cells, world seeds and (with rotation) the turns.
        die_yaw_deg: nominal die yaw, deg.
        die_yaw_jitter_deg: half-width of the uniform yaw jitter, deg.
        blank_fraction: extra blank trajectories per grid cell (rounded to a count).
        drawn_die_yaw: ``world_seed -> deg`` the world adds to the placement's yaw (the sim's
            die factor); None: the die lies at the placement's yaw (a real rig, or no die factor).
        die_xy_jitter_mm: half-width of the uniform jitter of each die about its cell's centre,
            in x and y, mm (0: at the centre); drawn from a generator of its own.

    Raises:
        ConfigError: non-positive rows/cols/step, a blank fraction outside [0, 1] or a jitter
            outside [0, step / 2].
    """
    if grid.rows < 1 or grid.cols < 1 or grid.step_mm <= 0:
        raise ConfigError(f"grid rows={grid.rows}, cols={grid.cols}, step_mm={grid.step_mm}: all must be > 0")
    if not 0.0 <= blank_fraction <= 1.0:
        raise ConfigError(f"blank_fraction={blank_fraction}: must be in [0, 1]")
    if not 0.0 <= die_xy_jitter_mm <= grid.step_mm / 2.0:
        half = grid.step_mm / 2.0
        raise ConfigError(f"die_xy_jitter_mm={die_xy_jitter_mm}: must be in [0, {half}] (half the cell pitch)")
    rng = np.random.default_rng(seed)
    cells = [(r, c) for c in range(grid.cols) for r in range(grid.rows)]
    n_blank = round(blank_fraction * len(cells))
    blank_cells = [cells[i] for i in rng.choice(len(cells), size=n_blank, replace=n_blank > len(cells))]
    turns = np.random.default_rng([seed, _YAW_STREAM])
    jitter = np.random.default_rng([seed, _XY_STREAM])
    plan = []
    for k, ((r, c), blank) in enumerate([(rc, False) for rc in cells] + [(rc, True) for rc in blank_cells]):
        x, y = cell_center_mm(grid, r, c)
        if die_xy_jitter_mm > 0:
            dx, dy = jitter.uniform(-die_xy_jitter_mm, die_xy_jitter_mm, size=2)
            x, y = x + float(dx), y + float(dy)
        yaw = die_yaw_deg + float(rng.uniform(-die_yaw_jitter_deg, die_yaw_jitter_deg))
        world_seed = int(rng.integers(2**31 - 1))
        start = arrival = 0.0
        if grid.yaw_range_deg > 0:
            u = float(turns.uniform())
            if not blank:
                lying = yaw + (0.0 if drawn_die_yaw is None else float(drawn_die_yaw(world_seed)))
                arrival = float(fold_yaw_deg(lying, DIE_SYMMETRY_DEG))
                lo = max(-grid.yaw_range_deg, arrival - _START_YAW_LIMIT_DEG)  # the start stays within +-45
                hi = min(grid.yaw_range_deg, arrival + _START_YAW_LIMIT_DEG)
                start = arrival - (lo + u * (hi - lo))
        plan.append(Trajectory(k, r, c, blank, x, y, yaw, world_seed, start, arrival))
    return plan
