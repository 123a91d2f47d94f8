"""The largest axis-aligned rectangle whose samples are all reachable.

On a boolean map ``ok[iy, ix]`` sampled at ``xs_mm[ix]``, ``ys_mm[iy]``, a
rectangle is a block of samples ``[ix0..ix1] x [iy0..iy1]`` that are all true;
its size is ``(xs[ix1] - xs[ix0]) x (ys[iy1] - ys[iy0])`` mm (corner to corner
sample). :func:`largest_rectangle` finds the block of largest area with the
row-histogram method: every maximal block is the widest one around some
column's run of true samples ending at some row, so scanning each row's
histogram with a stack visits them all in O(nx * ny).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Rectangle", "largest_rectangle"]


@dataclass(frozen=True)
class Rectangle:
    """An axis-aligned rectangle on the table, base frame.

    Attributes:
        x_mm: ``(lo, hi)`` along base x, mm.
        y_mm: ``(lo, hi)`` along base y, mm.
    """

    x_mm: tuple[float, float]
    y_mm: tuple[float, float]

    @property
    def area_mm2(self) -> float:
        """Area, mm^2."""
        return (self.x_mm[1] - self.x_mm[0]) * (self.y_mm[1] - self.y_mm[0])

    def contains(self, x_mm: tuple[float, float], y_mm: tuple[float, float], tol_mm: float = 1e-9) -> bool:
        """Whether the rectangle ``x_mm`` x ``y_mm`` lies inside this one."""
        return (
            self.x_mm[0] - tol_mm <= x_mm[0]
            and x_mm[1] <= self.x_mm[1] + tol_mm
            and self.y_mm[0] - tol_mm <= y_mm[0]
            and y_mm[1] <= self.y_mm[1] + tol_mm
        )

    def describe(self) -> str:
        """``x in [235, 275], y in [-60, 60] mm (40 x 120 mm)``."""
        w, h = self.x_mm[1] - self.x_mm[0], self.y_mm[1] - self.y_mm[0]
        return (
            f"x in [{self.x_mm[0]:g}, {self.x_mm[1]:g}], y in [{self.y_mm[0]:g}, {self.y_mm[1]:g}] mm "
            f"({w:g} x {h:g} mm)"
        )


def largest_rectangle(ok: np.ndarray, xs_mm: np.ndarray, ys_mm: np.ndarray) -> Rectangle | None:
    """The reachable block of largest area (ties: the first found, scanning rows up), or None if nothing is.

    Args:
        ok: (ny, nx) bool, true where reachable.
        xs_mm: (nx,) increasing sample x, mm.
        ys_mm: (ny,) increasing sample y, mm.

    Returns:
        The rectangle between its corner samples (a single sample is a 0 x 0 rectangle).
    """
    ok = np.asarray(ok, dtype=bool)
    ny, nx = ok.shape
    heights = np.zeros(nx, dtype=int)
    best, best_area = None, -1.0
    for iy in range(ny):
        heights = np.where(ok[iy], heights + 1, 0)
        stack: list[int] = []  # columns with increasing heights
        for ix in range(nx + 1):
            h = heights[ix] if ix < nx else 0
            while stack and heights[stack[-1]] >= h:
                top = stack.pop()
                height = heights[top]
                if height == 0:
                    continue
                left = stack[-1] + 1 if stack else 0
                right = ix - 1
                area = (xs_mm[right] - xs_mm[left]) * (ys_mm[iy] - ys_mm[iy - height + 1])
                if area > best_area:
                    best_area = area
                    best = Rectangle(
                        (float(xs_mm[left]), float(xs_mm[right])), (float(ys_mm[iy - height + 1]), float(ys_mm[iy]))
                    )
            stack.append(ix)
    return best
