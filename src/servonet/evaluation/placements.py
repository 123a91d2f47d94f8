"""Episode placements: where the die lies and where the TCP starts.

Either drawn by seed inside the coarse region (:func:`draw_placements`) or read
from a CSV file (:func:`read_placements`) with the columns
``die_x, die_y, die_yaw, start_x, start_y, start_z`` (mm, deg) and an optional
integer ``seed`` (drives the episode's random events), so anyone can keep a
private test set. :func:`write_placements` writes the same format.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from servonet.errors import ConfigError
from servonet.evaluation.config import SamplingConfig

__all__ = [
    "Placement",
    "PLACEMENT_COLUMNS",
    "draw_placements",
    "read_placements",
    "write_placements",
]

PLACEMENT_COLUMNS = ("die_x", "die_y", "die_yaw", "start_x", "start_y", "start_z")
_OPTIONAL = ("seed",)


@dataclass(frozen=True)
class Placement:
    """One episode's initial condition.

    Attributes:
        die_x_mm: die centre x on the table, base frame, mm.
        die_y_mm: die centre y, mm.
        die_yaw_deg: die yaw about base z, deg.
        start_pose: TCP start pose ``(x, y, z, α, β, γ)``, mm and deg.
        seed: seed of this episode's random events (die moves, pushes).
    """

    die_x_mm: float
    die_y_mm: float
    die_yaw_deg: float
    start_pose: tuple[float, float, float, float, float, float]
    seed: int

    def as_row(self) -> dict[str, float | int]:
        """The CSV row of this placement."""
        sx, sy, sz = self.start_pose[:3]
        return {
            "die_x": self.die_x_mm,
            "die_y": self.die_y_mm,
            "die_yaw": self.die_yaw_deg,
            "start_x": sx,
            "start_y": sy,
            "start_z": sz,
            "seed": self.seed,
        }


def _interval(region: Sequence[float], offset: Sequence[float], base: float, what: str) -> tuple[float, float]:
    lo = max(float(region[0]), base + float(offset[0]))
    hi = min(float(region[1]), base + float(offset[1]))
    if lo > hi:
        raise ConfigError(
            f"no die position for {what}: sampling region {list(region)} and start "
            f"{base:g} + relative window {list(offset)} do not overlap; widen "
            "sampling.region / sampling.relative or move the start pose"
        )
    return lo, hi


def draw_placements(
    n: int, sampling: SamplingConfig, start_poses: Sequence[Sequence[float]], seed: int | Sequence[int]
) -> list[Placement]:
    """Seeded placements; episode ``i`` starts from ``start_poses[i % len]``.

    The die is uniform in ``sampling.region`` ∩ (start xy + ``sampling.relative``),
    its yaw uniform in ``sampling.die_yaw_deg``.

    Args:
        n: number of placements.
        sampling: region, relative window and yaw range.
        start_poses: (k, 6) TCP start poses, mm and deg.
        seed: seed (or seed sequence); the same seed gives the same placements.

    Returns:
        ``n`` placements.

    Raises:
        ConfigError: ``n`` < 1, no start pose, or an empty region for a start.
    """
    if n < 1:
        raise ConfigError(f"episodes must be >= 1, got {n}")
    if len(start_poses) == 0:
        raise ConfigError("scenario has no start_poses; give at least one [x, y, z, a, b, g]")
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        start = tuple(float(v) for v in start_poses[i % len(start_poses)])
        if len(start) != 6:
            raise ConfigError(f"start pose {list(start)} must have 6 values [x, y, z, a, b, g]")
        xs = _interval(sampling.region.x_mm, sampling.relative.x_mm, start[0], f"start x={start[0]:g}")
        ys = _interval(sampling.region.y_mm, sampling.relative.y_mm, start[1], f"start y={start[1]:g}")
        out.append(
            Placement(
                die_x_mm=float(rng.uniform(*xs)),
                die_y_mm=float(rng.uniform(*ys)),
                die_yaw_deg=float(rng.uniform(sampling.die_yaw_deg[0], sampling.die_yaw_deg[1])),
                start_pose=start,
                seed=int(rng.integers(2**31 - 1)),
            )
        )
    return out


def read_placements(path: str | Path, orientation_deg: Sequence[float] = (0.0, 90.0, 0.0)) -> list[Placement]:
    """Reads and validates a placements CSV.

    Args:
        path: CSV with header ``die_x,die_y,die_yaw,start_x,start_y,start_z``
            (any order) and optional ``seed``; one row per episode.
        orientation_deg: start orientation ``(α, β, γ)`` of every episode, deg.

    Returns:
        One placement per row; a row without ``seed`` gets its 0-based row index.

    Raises:
        ConfigError: missing file, empty file, missing or unknown column, or a
            non-numeric / non-finite value (naming the file, row and column).
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"placements file {p} does not exist; give placements=FILE.csv")
    with p.open(newline="") as fh:
        reader = csv.DictReader(fh)
        header = [h.strip() for h in (reader.fieldnames or [])]
        if not header:
            raise ConfigError(f"{p}: empty file; expected header {','.join(PLACEMENT_COLUMNS)}[,seed]")
        missing = [c for c in PLACEMENT_COLUMNS if c not in header]
        unknown = [c for c in header if c not in PLACEMENT_COLUMNS + _OPTIONAL]
        if missing or unknown:
            raise ConfigError(
                f"{p}: header {header} — missing columns {missing}, unknown columns {unknown}; "
                f"expected {','.join(PLACEMENT_COLUMNS)} and optionally seed"
            )
        reader.fieldnames = header
        out = []
        for i, row in enumerate(reader):
            line = i + 2  # 1-based, after the header
            vals = {}
            for col in header:
                raw = (row.get(col) or "").strip()
                try:
                    v = float(raw)
                except ValueError:
                    raise ConfigError(f"{p}: row {line}, column {col}: {raw!r} is not a number") from None
                if not math.isfinite(v):
                    raise ConfigError(f"{p}: row {line}, column {col}: {raw!r} is not finite")
                if col == "seed" and (v != int(v) or v < 0):
                    raise ConfigError(f"{p}: row {line}, column seed: {raw!r} is not a non-negative integer")
                vals[col] = v
            out.append(
                Placement(
                    die_x_mm=vals["die_x"],
                    die_y_mm=vals["die_y"],
                    die_yaw_deg=vals["die_yaw"],
                    start_pose=(vals["start_x"], vals["start_y"], vals["start_z"], *map(float, orientation_deg)),  # type: ignore[arg-type]
                    seed=int(vals.get("seed", i)),
                )
            )
    if not out:
        raise ConfigError(f"{p}: header but no rows; add one row per episode")
    return out


def write_placements(path: str | Path, placements: Sequence[Placement]) -> Path:
    """Writes placements as CSV (the format :func:`read_placements` reads)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with p.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=[*PLACEMENT_COLUMNS, "seed"])
        w.writeheader()
        for pl in placements:
            w.writerow(pl.as_row())
    return p
