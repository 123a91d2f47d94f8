#!/usr/bin/env python
"""What the varied world costs (issue 11), as ratios measured in the same run.

Part 1, one process: median ms of one endoscope frame (render + sensor) at a
mid-approach pose in the nominal world and in the world with every factor on,
and of each sensor step alone (blur, gain + noise, MJPEG) on that frame.

Part 2: ``servonet-collect`` on a part of the coarse grid (``--part``), nominal
and with every factor on (``world.randomize.*.enabled=true``), alternated
``--rounds`` times; median frames/s of each and their ratio.

    MUJOCO_GL=egl .venv/bin/python scripts/bench_variation.py
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_collect import _median_ms, timed_collection
from servonet.kinematics import inverse_kinematics
from servonet.sim import FACTORS, SimCamera, SimCameraConfig, SimClock, SimWorld, WorldConfig
from servonet.sim.sensor import SensorEffects, apply_sensor

VARIED = [f"world.randomize.{f}.enabled=true" for f in FACTORS]


def _frame_ms(cfg: WorldConfig, repeats: int) -> float:
    """Median ms of a camera read (a new simulated instant each time) in the world of ``cfg``."""
    world = SimWorld(cfg)
    clock = SimClock(world.lock, cfg.substep_s)
    try:
        world.set_joints(inverse_kinematics(np.array([250.0, 3.0, 100.0, 0.0, 90.0, 0.0]), np.zeros(6)))
        world.place_die(255.0, 0.0)
        if cfg.randomize.enabled_factors():
            world.vary(3)
        camera = SimCamera(SimCameraConfig(), world, clock)

        def read() -> None:
            clock.advance(1 / 30)
            camera.read()

        return _median_ms(read, repeats, 20)
    finally:
        world.close()


def frame_costs(repeats: int) -> dict[str, float]:
    """Median ms per endoscope frame, nominal world against each factor on (and all at once)."""
    nominal = WorldConfig()
    varied = WorldConfig()
    for f in FACTORS:
        getattr(varied.randomize, f).enabled = True
    world = SimWorld(nominal)
    try:
        world.set_joints(inverse_kinematics(np.array([250.0, 3.0, 100.0, 0.0, 90.0, 0.0]), np.zeros(6)))
        world.place_die(255.0, 0.0)
        image = world.render_endoscope()
    finally:
        world.close()
    rng = np.random.default_rng(0)
    return {
        "frame_nominal_ms": _frame_ms(nominal, repeats),
        "frame_all_factors_ms": _frame_ms(varied, repeats),
        "blur_ms": _median_ms(lambda: apply_sensor(image, SensorEffects(blur_sigma_px=1.0), rng), repeats, 20),
        "gain_noise_ms": _median_ms(
            lambda: apply_sensor(image, SensorEffects(gain=1.1, noise_std=2.0), rng), repeats, 20
        ),
        "mjpeg_ms": _median_ms(lambda: apply_sensor(image, SensorEffects(jpeg_quality=75), rng), repeats, 20),
    }


def main() -> None:
    """Prints the frame-cost table and the collection-time comparison."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--rounds", type=int, default=2, help="alternated collections of each kind (part 2)")
    parser.add_argument("--part", nargs="*", default=["grid.rows=1", "grid.cols=4"], help="coarse-grid overrides")
    args = parser.parse_args()

    costs = frame_costs(args.repeats)
    print("per-frame costs, median ms: " + ", ".join(f"{k} {v:.2f}" for k, v in costs.items()))
    print(f"frame, all factors / nominal: {costs['frame_all_factors_ms'] / costs['frame_nominal_ms']:.2f}x")
    rates: dict[str, list[float]] = {"nominal": [], "varied": []}
    with tempfile.TemporaryDirectory(prefix="bench_variation_") as tmp:
        for k in range(args.rounds):
            for name, extra in (("nominal", []), ("varied", VARIED)):
                r = timed_collection(Path(tmp) / f"{name}{k}", ["grid=coarse", *args.part, *extra])
                rates[name].append(r["frames_per_s"])
                print(
                    f"{name} round {k}: {r['frames']} frames in {r['wall_s']:.1f} s = {r['frames_per_s']:.1f} frames/s"
                )
    nominal, varied = (statistics.median(rates[n]) for n in ("nominal", "varied"))
    print(f"collection, varied / nominal wall time per frame: {nominal / varied:.2f}x")


if __name__ == "__main__":
    main()
