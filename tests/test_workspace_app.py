"""servonet-workspace: the map, the rectangle and the fits, against a brute-force oracle."""

from __future__ import annotations

import itertools
import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from conftest import compose_app
from servonet.apps.workspace import workspace_report
from servonet.kinematics import MECA500, inverse_kinematics

pytestmark = pytest.mark.slow  # every test here uses a heavy fixture (the fast lane skips the module)

WIDE = replace(MECA500, joint_limits_deg=np.array([[-359.0, 359.0]] * 5 + [[-36000.0, 36000.0]]))
BASE = np.array([255.0, 0.0, 190.0, 0.0, 90.0, 0.0])


def _oracle_ok(x: float, y: float, margin_deg: float = 1.0) -> bool:
    """Reachable with the margin: the IK the arm follows from the base pose, ranges checked here."""
    q = inverse_kinematics(np.array([x, y, 17.0, 0.0, 90.0, 0.0]), inverse_kinematics(BASE, np.zeros(6)), WIDE)
    lim = MECA500.joint_limits_deg
    return bool(np.all(q >= lim[:, 0] + margin_deg) and np.all(q <= lim[:, 1] - margin_deg))


@pytest.mark.slow  # a reach map and its brute-force oracle
def test_rectangle_and_fits_match_a_brute_force_oracle(tmp_path):
    xs = np.arange(200.0, 260.1, 5.0)
    cfg = compose_app(
        "workspace",
        [
            "map.x_mm=[200,260]",
            "map.y_mm=[-60,60]",
            "map.step_mm=5",
            "map.approach=false",
            "grid.center_x_mm=230",  # the thesis's coarse grid: x in [210, 250]
            "grid.base_pose=[230,0,190,0,90,0]",
            "sampling.region.x_mm=[235,255]",
            f"out={tmp_path}",
        ],
    )
    report = workspace_report(cfg)
    ok = np.array([[_oracle_ok(x, y) for x in xs] for y in np.arange(-60.0, 60.1, 5.0)])
    ys5 = np.arange(-60.0, 60.1, 5.0)
    assert report["map"]["reachable"] == int(ok.sum()) and report["map"]["samples"] == ok.size
    best, best_rect = -1.0, None
    for (iy0, iy1), (ix0, ix1) in itertools.product(
        itertools.combinations_with_replacement(range(len(ys5)), 2),
        itertools.combinations_with_replacement(range(len(xs)), 2),
    ):
        area = (xs[ix1] - xs[ix0]) * (ys5[iy1] - ys5[iy0])
        if area > best and ok[iy0 : iy1 + 1, ix0 : ix1 + 1].all():
            best, best_rect = area, ([xs[ix0], xs[ix1]], [ys5[iy0], ys5[iy1]])
    rect = report["rectangle"]
    area = (rect["x_mm"][1] - rect["x_mm"][0]) * (rect["y_mm"][1] - rect["y_mm"][0])
    assert area == pytest.approx(best) and best_rect is not None
    # the thesis grid: the cells near y = 0 at x = 215 and 225 need J5 past its range
    cells = {tuple(c["cell"]) for c in report["grid"]["unreachable"]}
    centres = {(r, c): (215.0 + 10 * r, -60.0 + 10 * c) for r in range(4) for c in range(13)}
    oracle_cells = {rc for rc, (x, y) in centres.items() if not _oracle_ok(x, y)}
    assert cells == oracle_cells and (0, 6) in cells and (1, 6) in cells and (3, 6) not in cells
    assert "needs J5 = -122.1 deg, outside its range [-115, 115]" in next(
        c["why"] for c in report["grid"]["unreachable"] if c["cell"] == [0, 6]
    )
    assert report["grid"]["inside_rectangle"] is False
    assert report["region"]["fits"] is True  # x in [235, 255], y in [-60, 60]
    assert json.loads((tmp_path / "workspace.json").read_text())["rectangle"] == rect
    png = tmp_path / "reachable_region.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and 10_000 < png.stat().st_size < 200_000


@pytest.mark.slow  # the workspace CLI in a subprocess
def test_cli_prints_the_rectangle_and_exits_4_when_the_grid_does_not_fit(tmp_path):
    args = ["map.x_mm=[220,280]", "map.y_mm=[-70,70]", "map.step_mm=5"]
    ok = subprocess.run(
        [sys.executable, "-m", "servonet.cli.workspace", *args, f"out={tmp_path / 'a'}"],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert ok.returncode == 0, ok.stderr[-2000:]
    assert "largest reachable rectangle: x in [" in ok.stdout
    assert "52 of 52 cells reachable" in ok.stdout and "fits: yes; inside the rectangle: yes" in ok.stdout
    bad = subprocess.run(
        [sys.executable, "-m", "servonet.cli.workspace", *args, "grid.center_x_mm=230", f"out={tmp_path / 'b'}"],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert bad.returncode == 4, bad.stderr[-2000:]
    assert "38 of 52 cells reachable" in bad.stdout and "fits: NO" in bad.stdout
    assert (
        "unreachable cell [0, 6]: coarse grid cell (0, 6) hover [215.0, 0.0, 17.0] needs J5 = -122.1 deg" in bad.stdout
    )
