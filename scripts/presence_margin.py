#!/usr/bin/env python
"""The margin of the "no target, no motion" gate for an exported coarse policy.

Renders the endoscope over random die placements in the evaluation region from
several heights above the grid's base xy, with the die, and then the blank table
from above each placement (or from the base xy where the arm does not reach),
and prints percentiles of the norm of the policy's raw linear output.
A policy's gate belongs between the blank maximum and the die minimum: the
export measures it on the training data (policy.json ``presence``,
:mod:`servonet.deploy.presence`); this script checks it on unseen renders.

    MUJOCO_GL=egl .venv/bin/python scripts/presence_margin.py runs/demo/policies/coarse
"""

from __future__ import annotations

import argparse
import contextlib

import numpy as np
from hydra import compose, initialize_config_dir

from servonet.conf import CONF_DIR
from servonet.config_utils import as_schema
from servonet.deploy.policy import Policy
from servonet.errors import JointLimitError, UnreachableError
from servonet.kinematics import inverse_kinematics
from servonet.schemas import register_all
from servonet.sim import SimWorld
from servonet.sim.world_config import WorldConfig


def main() -> None:
    """Parses the command line, runs the measurement and prints (writes) its results."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("policy", help="exported policy folder (or models:/ URI)")
    parser.add_argument("--heights-mm", type=float, nargs="+", default=[300.0, 250.0, 190.0, 100.0])
    parser.add_argument("--placements", type=int, default=30, help="per height")
    parser.add_argument("--x-mm", type=float, nargs=2, help="die x range (default: the sampling region's)")
    parser.add_argument("--y-mm", type=float, nargs=2, help="die y range (default: the sampling region's)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    register_all()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        cfg = compose("collect")
        region = compose("evaluate", ["policy.coarse=unused"]).sampling.region
    x_range = args.x_mm or [float(v) for v in region.x_mm]
    y_range = args.y_mm or [float(v) for v in region.y_mm]
    world = SimWorld(as_schema(cfg.world, WorldConfig))
    policy = Policy.load(args.policy)
    rng = np.random.default_rng(args.seed)
    base = np.asarray(cfg.grid.base_pose, dtype=float)
    try:
        for z in args.heights_mm:
            die, blank = [], []
            for _ in range(args.placements):
                x, y = rng.uniform(*x_range), rng.uniform(*y_range)
                world.set_joints(inverse_kinematics(np.array([*base[:2], z, *base[3:]]), np.zeros(6)))
                world.place_die(x, y)
                die.append(np.linalg.norm(policy.predict(world.render_endoscope())[:3]))
                world.remove_die()  # the table where the die was, from above it when the arm reaches
                with contextlib.suppress(UnreachableError, JointLimitError):
                    world.set_joints(inverse_kinematics(np.array([x, y, z, *base[3:]]), np.zeros(6)))
                blank.append(np.linalg.norm(policy.predict(world.render_endoscope())[:3]))
            d, b = np.percentile(die, [0, 5, 50]), np.percentile(blank, [50, 95, 100])
            print(
                f"z = {z:5.0f} mm   die in view: min {d[0]:.2f} p5 {d[1]:.2f} median {d[2]:.2f}   "
                f"blank: median {b[0]:.2f} p95 {b[1]:.2f} max {b[2]:.2f}"
            )
    finally:
        world.close()


if __name__ == "__main__":
    main()
