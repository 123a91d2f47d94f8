#!/usr/bin/env python
"""The endoscope's view of one die in the nominal world and under each variation factor.

One frame per factor (world.randomize.<factor> alone, drawn from ``--seed``) and one
with every factor on, at a mid-approach pose over the die, through the simulated
camera (sensor effects and latency included); written as one labelled PNG grid.

    MUJOCO_GL=egl .venv/bin/python scripts/figure_variation.py --out notebooks/figures/variation.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from servonet.kinematics import inverse_kinematics
from servonet.sim import FACTORS, SimCamera, SimCameraConfig, SimClock, SimWorld, WorldConfig


def frame(factors: tuple[str, ...], seed: int, pose: np.ndarray, die: tuple[float, float]) -> np.ndarray:
    """(H, W, 3) uint8 RGB endoscope frame with ``factors`` drawn from ``seed`` (none: nominal)."""
    cfg = WorldConfig()
    for f in factors:
        getattr(cfg.randomize, f).enabled = True
    world = SimWorld(cfg)
    clock = SimClock(world.lock, cfg.substep_s)
    try:
        world.set_joints(inverse_kinematics(pose, np.zeros(6)))
        world.place_die(*die)
        world.vary(seed, anchor_xy_mm=die)
        camera = SimCamera(SimCameraConfig(), world, clock)
        clock.advance(0.2)  # past any drawn latency
        return camera.read().image
    finally:
        world.close()


def main() -> None:
    """Writes the grid: nominal, each factor alone, all at once."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("notebooks/figures/variation.png"))
    parser.add_argument("--seed", type=int, default=22)  # a draw with clutter in view
    parser.add_argument("--pose", type=float, nargs=6, default=[255.0, 0.0, 70.0, 0.0, 90.0, 0.0])
    parser.add_argument("--width", type=int, default=320, help="width of each tile, px")
    args = parser.parse_args()
    die = (255.0, 0.0)
    panels = [("nominal", ())] + [(f, (f,)) for f in FACTORS] + [("all", FACTORS)]
    tiles = []
    for label, factors in panels:
        image = frame(factors, args.seed, np.array(args.pose), die)
        h = round(image.shape[0] * args.width / image.shape[1])
        tile = cv2.resize(image, (args.width, h), interpolation=cv2.INTER_AREA)
        cv2.putText(tile, label, (8, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (255, 255, 0), 2, cv2.LINE_AA)
        tiles.append(tile)
    cols = 3
    rows = [np.hstack(tiles[i : i + cols]) for i in range(0, len(tiles), cols)]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(args.out), cv2.cvtColor(np.vstack(rows), cv2.COLOR_RGB2BGR))
    print(f"wrote {args.out} ({len(tiles)} panels, seed {args.seed})")


if __name__ == "__main__":
    main()
