#!/usr/bin/env python
"""Where a collected frame's time goes, and how fast ``servonet-collect`` runs.

Part 1, one process: medians of the per-frame costs — endoscope render,
PNG encode with libpng's adaptive filter (``all``, the baseline) and with
``none`` (the default), and one IK solve — each over ``--repeats`` rounds.

Part 2: ``servonet-collect`` on a part of the coarse grid (``--part``) with
``workers=1`` (the baseline) and with the default ``workers`` (auto), frames/s
of each and their ratio, in the same run. ``--full`` adds the whole coarse
grid (52 cells, 15 mm/s) with the defaults, wall time against the 120 s goal.

    MUJOCO_GL=egl .venv/bin/python scripts/bench_collect.py
    MUJOCO_GL=egl .venv/bin/python scripts/bench_collect.py --full
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_dir

from servonet.conf import CONF_DIR
from servonet.config_utils import as_schema
from servonet.data.image import encode_png
from servonet.kinematics import inverse_kinematics
from servonet.schemas import register_all
from servonet.sim import SimWorld
from servonet.sim.world_config import WorldConfig

GOAL_S = 120.0


def _median_ms(fn: Callable[[], object], repeats: int, inner: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(inner):
            fn()
        times.append((time.perf_counter() - start) / inner * 1e3)
    return statistics.median(times)


def frame_costs(repeats: int) -> dict[str, float]:
    """Median ms of render, PNG encode (all / none) and IK at a mid-approach pose."""
    register_all()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        cfg = compose("collect")
    world = SimWorld(as_schema(cfg.world, WorldConfig))
    try:
        pose = np.array([232.0, 3.0, 100.0, 0.0, 90.0, 0.0])
        q = inverse_kinematics(pose, np.zeros(6))
        world.place_die(255.0, 0.0)
        world.set_joints(q)
        image = world.render_endoscope()
        return {
            "render_ms": _median_ms(world.render_endoscope, repeats, 20),
            "png_all_ms": _median_ms(lambda: encode_png(image, cfg.png_compression, "all"), repeats, 20),
            "png_none_ms": _median_ms(lambda: encode_png(image, cfg.png_compression, "none"), repeats, 20),
            "ik_ms": _median_ms(lambda: inverse_kinematics(pose, q), repeats, 50),
        }
    finally:
        world.close()


def timed_collection(out: Path, overrides: list[str]) -> dict[str, float]:
    """Wall time and frames/s of one ``servonet-collect`` run (a fresh folder)."""
    cmd = [
        str(Path(sys.executable).parent / "servonet-collect"),
        f"out={out}",
        "progress=false",
        f"hydra.run.dir={out.parent / (out.name + '_hydra')}",
        *overrides,
    ]
    start = time.perf_counter()
    run = subprocess.run(cmd, env={**os.environ, "MUJOCO_GL": "egl"}, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if run.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{run.stderr[-3000:]}")
    frames = json.loads((out / "meta.json").read_text())["n_frames"]
    return {"wall_s": wall, "frames": frames, "frames_per_s": frames / wall}


def main() -> None:
    """Parses the command line, runs the measurement and prints (writes) its results."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument(
        "--part",
        nargs="*",
        default=["grid.rows=1", "grid.cols=4"],
        help="overrides selecting the part of the coarse grid for part 2",
    )
    parser.add_argument("--full", action="store_true", help="also time the whole coarse grid")
    args = parser.parse_args()

    costs = frame_costs(args.repeats)
    print("per-frame costs, median ms: " + ", ".join(f"{k} {v:.2f}" for k, v in costs.items()))
    print(f"PNG encode all/none: {costs['png_all_ms'] / costs['png_none_ms']:.2f}x")
    with tempfile.TemporaryDirectory(prefix="bench_collect_") as tmp:
        serial = timed_collection(Path(tmp) / "serial", ["grid=coarse", *args.part, "workers=1"])
        auto = timed_collection(Path(tmp) / "auto", ["grid=coarse", *args.part])
        for name, r in (("workers=1", serial), ("workers=auto", auto)):
            print(f"{name}: {r['frames']} frames in {r['wall_s']:.1f} s = {r['frames_per_s']:.1f} frames/s")
        print(f"auto / serial: {auto['frames_per_s'] / serial['frames_per_s']:.2f}x")
        if args.full:
            full = timed_collection(Path(tmp) / "full", ["grid=coarse"])
            verdict = "met" if full["wall_s"] < GOAL_S else "MISSED"
            print(
                f"full coarse grid: {full['frames']} frames in {full['wall_s']:.1f} s "
                f"({full['frames_per_s']:.1f} frames/s); goal < {GOAL_S:.0f} s {verdict}"
            )


if __name__ == "__main__":
    main()
