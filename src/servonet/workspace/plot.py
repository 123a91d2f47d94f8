"""The reachable arrival region as a PNG: the map, the grid's cells, the evaluation region, the largest rectangle."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.patches import Patch
from matplotlib.patches import Rectangle as Box

from servonet.workspace.rectangle import Rectangle
from servonet.workspace.region import ReachMap

__all__ = ["CellMark", "plot_reach_map"]

# map classes: 0 reachable, 1 J5 (range or margin), 2 another joint, 3 out of reach or singular
_COLOURS = ListedColormap(["#cfe8cf", "#f4c38a", "#e59a9a", "#d0d0d0"])
_LABELS = ("reachable", "J5 past its range or margin", "another joint past its range or margin", "out of reach")


@dataclass(frozen=True)
class CellMark:
    """One grid cell on the figure.

    Attributes:
        x_mm, y_mm: cell centre, mm.
        size_mm: cell edge, mm.
        ok: the cell passed its checks (hover, base pose, MoveLin).
    """

    x_mm: float
    y_mm: float
    size_mm: float
    ok: bool


def _classes(m: ReachMap) -> np.ndarray:
    out = np.full(m.ok.shape, 3, dtype=int)
    joint_fault = np.isin(m.kind, ["joint_range", "joint_margin"])
    out[joint_fault] = np.where(m.joint[joint_fault] == 5, 1, 2)
    out[m.ok] = 0
    return out


def plot_reach_map(
    m: ReachMap,
    path: str | Path,
    cells: Sequence[CellMark],
    cells_label: str,
    region: tuple[tuple[float, float], tuple[float, float]] | None,
    rectangle: Rectangle | None,
    title: str,
    dpi: int = 100,
) -> Path:
    """Writes the figure.

    Args:
        m: the map.
        path: PNG to write.
        cells: the grid cells (unreachable ones crossed out).
        cells_label: legend entry of the cells.
        region: the evaluation region ``((x_lo, x_hi), (y_lo, y_hi))`` mm, or None.
        rectangle: the largest reachable rectangle, or None.
        title: figure title.
        dpi: resolution.

    Returns:
        ``path``.
    """
    fig, ax = plt.subplots(figsize=(7.0, 7.5))
    dx = m.xs_mm[1] - m.xs_mm[0] if m.xs_mm.size > 1 else 1.0
    dy = m.ys_mm[1] - m.ys_mm[0] if m.ys_mm.size > 1 else 1.0
    extent = (m.xs_mm[0] - dx / 2, m.xs_mm[-1] + dx / 2, m.ys_mm[0] - dy / 2, m.ys_mm[-1] + dy / 2)
    ax.imshow(_classes(m), origin="lower", extent=extent, cmap=_COLOURS, vmin=-0.5, vmax=3.5, interpolation="nearest")
    handles = [Patch(color=_COLOURS(i), label=label) for i, label in enumerate(_LABELS)]
    for c in cells:
        h = c.size_mm / 2
        ax.add_patch(
            Box((c.x_mm - h, c.y_mm - h), c.size_mm, c.size_mm, fill=False, lw=0.6, ec="#2f6f2f" if c.ok else "#b00000")
        )
        if not c.ok:
            ax.plot([c.x_mm - h, c.x_mm + h], [c.y_mm - h, c.y_mm + h], color="#b00000", lw=0.8)
            ax.plot([c.x_mm - h, c.x_mm + h], [c.y_mm + h, c.y_mm - h], color="#b00000", lw=0.8)
    if cells:
        handles.append(Patch(fill=False, ec="#2f6f2f", label=f"{cells_label} (crossed: unreachable)"))
    if region is not None:
        (x0, x1), (y0, y1) = region
        ax.add_patch(Box((x0, y0), x1 - x0, y1 - y0, fill=False, lw=1.6, ec="#1f4fb4", ls="--"))
        handles.append(Patch(fill=False, ec="#1f4fb4", ls="--", label="evaluation region (sampling.region)"))
    if rectangle is not None:
        (x0, x1), (y0, y1) = rectangle.x_mm, rectangle.y_mm
        ax.add_patch(Box((x0, y0), x1 - x0, y1 - y0, fill=False, lw=1.4, ec="k", ls=":"))
        handles.append(Patch(fill=False, ec="k", ls=":", label=f"largest reachable rectangle {rectangle.describe()}"))
    ax.set_xlabel("base x (mm)")
    ax.set_ylabel("base y (mm)")
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.08), fontsize=8, ncol=1, frameon=False)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out
