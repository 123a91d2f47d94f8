"""What ``servonet-workspace`` does: map the reachable arrival region, check a grid and the evaluation region.

From a composed ``conf/workspace.yaml``: the arrival height, orientation and
approach start are the grid's (``grid.z_arrival_mm``, ``grid.base_pose``); the
table grid is ``map``; the evaluation region is ``sampling.region``. It writes
``reachable_region.png`` and ``workspace.json`` into ``out`` and returns the
report (the lines it prints are :func:`report_lines`).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig

from servonet.config_utils import as_schema
from servonet.data.config import GridConfig
from servonet.data.grid import cell_center_mm, cell_targets
from servonet.evaluation.config import SamplingConfig
from servonet.kinematics import inverse_kinematics
from servonet.workspace import (
    Floor,
    ReachMap,
    ReachMapConfig,
    WorkspaceConfig,
    axis_samples,
    check_arrival_height,
    evaluate_targets,
    fmt_point,
    pose_reach,
    reach_map,
    table_floor,
)
from servonet.workspace.plot import CellMark, plot_reach_map

__all__ = ["report_lines", "workspace_report"]


def _margin_text(r: Any) -> str:
    lo, hi = r.range_deg
    return f"J{r.joint} = {r.value_deg:.1f} deg of [{lo:g}, {hi:g}] ({r.margin_deg:.1f} deg inside)"


def _cells(grid: GridConfig, ws: WorkspaceConfig, floor: Floor | None) -> list[dict]:
    out = []
    for c in range(grid.cols):
        for r in range(grid.rows):
            x, y = cell_center_mm(grid, r, c)
            pre, errors = evaluate_targets(cell_targets(grid, r, c, floor), ws)
            why = "" if not errors else str(errors[0]) + (f" (+{len(errors) - 1} more)" if len(errors) > 1 else "")
            out.append({"cell": [r, c], "x_mm": x, "y_mm": y, "ok": not errors, "margin": pre.worst, "why": why})
    return out


def _region_check(
    m: ReachMap,
    region: Any,
    ws: WorkspaceConfig,
    seed: np.ndarray,
    orientation: Sequence[float] | np.ndarray,
    floor: Floor | None,
) -> dict:
    x, y = tuple(region.x_mm), tuple(region.y_mm)
    inside = m.inside(x, y)
    corners = [
        pose_reach(np.array([cx, cy, m.z_mm, *orientation]), ws, seed_deg=seed, floor=floor) for cx in x for cy in y
    ]
    ok_samples = int(m.ok[inside].sum())
    fits = bool(m.ok[inside].all() and all(c.ok for c in corners))
    usable = [c for c in corners if c.ok]
    margins = np.where(inside & m.ok, m.margin_deg, np.inf)
    iy, ix = np.unravel_index(int(np.argmin(margins)), margins.shape)
    return {
        "x_mm": list(x),
        "y_mm": list(y),
        "samples": int(inside.sum()),
        "reachable_samples": ok_samples,
        "corners_ok": [c.ok for c in corners],
        "fits": fits,
        "smallest_margin_deg": None if not np.isfinite(margins[iy, ix]) else float(margins[iy, ix]),
        "smallest_margin_at": [float(m.xs_mm[ix]), float(m.ys_mm[iy])],
        "smallest_margin_joint": int(m.joint[iy, ix]),
        "first_refusal": next((c.error("corner").args[0] for c in corners if not c.ok), None)
        if len(usable) < 4
        else None,
    }


def workspace_report(cfg: DictConfig) -> dict:
    """Maps the region, checks the grid's cells and the evaluation region, writes the figure and the JSON.

    Returns:
        The report (``map``, ``rectangle``, ``grid``, ``region``, ``lines``, ``figure``).

    Raises:
        ReachabilityError: the grid's arrival height is below the table floor.
    """
    ws: WorkspaceConfig = as_schema(cfg.workspace, WorkspaceConfig)
    grid: GridConfig = as_schema(cfg.grid, GridConfig)
    sampling: SamplingConfig = as_schema(cfg.sampling, SamplingConfig)
    mcfg: ReachMapConfig = as_schema(cfg.map, ReachMapConfig)
    check_arrival_height(grid.z_arrival_mm, ws, key="grid.z_arrival_mm")
    floor = table_floor(ws)
    base = np.asarray(grid.base_pose, dtype=float)
    xs = axis_samples(mcfg.x_mm[0], mcfg.x_mm[1], mcfg.step_mm)
    ys = axis_samples(mcfg.y_mm[0], mcfg.y_mm[1], mcfg.step_mm)
    m = reach_map(xs, ys, grid.z_arrival_mm, base[3:], ws, start_pose=base, approach=mcfg.approach, floor=floor)
    rect = m.largest_rectangle()
    cells = _cells(grid, ws, floor)
    half_x, half_y = grid.rows * grid.step_mm / 2, grid.cols * grid.step_mm / 2
    cells_x = (grid.center_x_mm - half_x, grid.center_x_mm + half_x)
    cells_y = (grid.center_y_mm - half_y, grid.center_y_mm + half_y)
    seed = inverse_kinematics(base, np.asarray(ws.seed_joints_deg, dtype=float))
    region = _region_check(m, sampling.region, ws, seed, base[3:], floor)
    out = Path(cfg.out)
    title = (
        f"reachable arrival at z = {grid.z_arrival_mm:g} mm, orientation {base[3:].tolist()}\n"
        f"(joint margin {ws.joint_margin_deg:g} deg, condition number <= {ws.singularity.max_condition_number:g})"
        + (f", approached from {fmt_point(base)}" if mcfg.approach else "")
    )
    figure = plot_reach_map(
        m,
        out / "reachable_region.png",
        [CellMark(c["x_mm"], c["y_mm"], grid.step_mm, c["ok"]) for c in cells],
        f"{grid.kind} grid cells",
        ((sampling.region.x_mm[0], sampling.region.x_mm[1]), (sampling.region.y_mm[0], sampling.region.y_mm[1])),
        rect,
        title,
    )
    worst = min((c for c in cells if c["ok"]), key=lambda c: c["margin"].margin_deg, default=None)
    report = {
        "arrival_z_mm": grid.z_arrival_mm,
        "orientation_deg": base[3:].tolist(),
        "base_pose": base.tolist(),
        "joint_margin_deg": ws.joint_margin_deg,
        "max_condition_number": ws.singularity.max_condition_number,
        "floor_mm": floor.z_mm,
        "map": {
            "x_mm": list(mcfg.x_mm),
            "y_mm": list(mcfg.y_mm),
            "step_mm": mcfg.step_mm,
            "approach": mcfg.approach,
            "samples": int(m.ok.size),
            "reachable": int(m.ok.sum()),
        },
        "rectangle": None if rect is None else {"x_mm": list(rect.x_mm), "y_mm": list(rect.y_mm)},
        "grid": {
            "kind": grid.kind,
            "rows": grid.rows,
            "cols": grid.cols,
            "step_mm": grid.step_mm,
            "center_mm": [grid.center_x_mm, grid.center_y_mm],
            "cells_x_mm": list(cells_x),
            "cells_y_mm": list(cells_y),
            "reachable_cells": sum(c["ok"] for c in cells),
            "inside_rectangle": bool(rect is not None and rect.contains(cells_x, cells_y)),
            "unreachable": [{"cell": c["cell"], "why": c["why"]} for c in cells if not c["ok"]],
            "smallest_margin": None
            if worst is None
            else {
                "cell": worst["cell"],
                "text": _margin_text(worst["margin"]),
                "margin_deg": worst["margin"].margin_deg,
            },
        },
        "region": region
        | {"inside_rectangle": bool(rect is not None and rect.contains(region["x_mm"], region["y_mm"]))},
        "figure": str(figure),
    }
    report["lines"] = report_lines(report)
    (out / "workspace.json").write_text(json.dumps(report, indent=2))
    return report


def _yes(flag: bool) -> str:
    return "yes" if flag else "NO"


def report_lines(r: dict) -> list[str]:
    """The printed summary of :func:`workspace_report`."""
    mp, g, reg = r["map"], r["grid"], r["region"]
    rect = r["rectangle"]
    lines = [
        (
            f"arrival at z = {r['arrival_z_mm']:g} mm, orientation {r['orientation_deg']}, "
            f"base pose {fmt_point(r['base_pose'])}; joint margin {r['joint_margin_deg']:g} deg, "
            f"condition number <= {r['max_condition_number']:g}, TCP floor z = {r['floor_mm']:g} mm"
        ),
        (
            f"map x in [{mp['x_mm'][0]:g}, {mp['x_mm'][1]:g}], y in [{mp['y_mm'][0]:g}, {mp['y_mm'][1]:g}] mm "
            f"every {mp['step_mm']:g} mm{' (with the approach from the base pose)' if mp['approach'] else ''}: "
            f"{mp['reachable']} of {mp['samples']} samples reachable"
        ),
        "largest reachable rectangle: "
        + (
            "none"
            if rect is None
            else f"x in [{rect['x_mm'][0]:g}, {rect['x_mm'][1]:g}], y in [{rect['y_mm'][0]:g}, {rect['y_mm'][1]:g}] "
            f"mm ({rect['x_mm'][1] - rect['x_mm'][0]:g} x {rect['y_mm'][1] - rect['y_mm'][0]:g} mm)"
        ),
        (
            f"{g['kind']} grid {g['rows']} x {g['cols']} cells of {g['step_mm']:g} mm around "
            f"({g['center_mm'][0]:g}, {g['center_mm'][1]:g}), "
            f"cells x in [{g['cells_x_mm'][0]:g}, {g['cells_x_mm'][1]:g}], "
            f"y in [{g['cells_y_mm'][0]:g}, {g['cells_y_mm'][1]:g}] mm: "
            f"{g['reachable_cells']} of {g['rows'] * g['cols']} "
            f"cells reachable (hover, base pose, MoveLin); fits: {_yes(not g['unreachable'])}; "
            f"inside the rectangle: {_yes(g['inside_rectangle'])}"
        ),
    ]
    if g["smallest_margin"] is not None:
        lines.append(
            f"  smallest margin over the cells: {g['smallest_margin']['text']} at cell {g['smallest_margin']['cell']}"
        )
    for c in g["unreachable"]:
        lines.append(f"  unreachable cell {c['cell']}: {c['why']}")
    lines.append(
        f"evaluation region (sampling.region) x in [{reg['x_mm'][0]:g}, {reg['x_mm'][1]:g}], "
        f"y in [{reg['y_mm'][0]:g}, {reg['y_mm'][1]:g}] mm: {reg['reachable_samples']} of {reg['samples']} samples "
        f"and {sum(reg['corners_ok'])} of 4 corners reachable; fits: {_yes(reg['fits'])}; "
        f"inside the rectangle: {_yes(reg['inside_rectangle'])}"
    )
    if reg["smallest_margin_deg"] is not None:
        lines.append(
            f"  smallest margin in the region: J{reg['smallest_margin_joint']} {reg['smallest_margin_deg']:.1f} deg "
            f"inside its range at {fmt_point([*reg['smallest_margin_at'], r['arrival_z_mm']])}"
        )
    if reg["first_refusal"]:
        lines.append(f"  {reg['first_refusal']}")
    lines.append(f"figure: {r['figure']}")
    return lines
