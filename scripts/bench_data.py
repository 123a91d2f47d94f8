#!/usr/bin/env python
"""Samples/s of the DataModule's memory-mapped cache vs decoding the PNG per item.

Both paths produce the same sample (3, H, W) float32 in [0, 1] plus its label,
one process, same random item order; each is timed ``--repeats`` times and
the medians and their ratio are printed.

    MUJOCO_GL=egl .venv/bin/python scripts/bench_data.py --dataset runs/data/coarse
    MUJOCO_GL=egl .venv/bin/python scripts/bench_data.py          # collects a tiny dataset first
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from servonet.data import VelocityDataModule, image_tensor, load_dataset
from servonet.data.format import FRAMES_DIR
from servonet.data.image import decode_png, preprocess_image

ROOT = Path(__file__).resolve().parents[1]


class PngItems:
    """The baseline: every item read, decoded and resized from its PNG."""

    def __init__(self, folder: Path, image_hw: tuple[int, int]):
        _, self.table = load_dataset(folder)
        self.frames = Path(folder) / FRAMES_DIR
        self.image_hw = image_hw

    def __getitem__(self, i: int) -> tuple[torch.Tensor, torch.Tensor]:
        path = self.frames / self.table.names[i]
        rgb = preprocess_image(decode_png(path.read_bytes(), str(path)), self.image_hw)
        return image_tensor(rgb), torch.from_numpy(self.table.labels[i])


def _rate(items: Any, order: np.ndarray) -> float:  # any indexable dataset
    start = time.perf_counter()
    for i in order:
        _ = items[int(i)]  # the access (decode, augment) is what is timed
    return len(order) / (time.perf_counter() - start)


def _tiny_dataset(out: Path) -> Path:
    sys.path.insert(0, str(ROOT / "tests"))
    from conftest import TINY_COARSE_OVERRIDES, collect_tiny

    return collect_tiny(out, TINY_COARSE_OVERRIDES)


def main() -> None:
    """Parses the command line, runs the measurement and prints (writes) its results."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dataset", type=Path, help="dataset folder (default: collect a tiny one)")
    parser.add_argument("--image-hw", type=int, nargs=2, default=[240, 320])
    parser.add_argument("--items", type=int, default=300, help="items per timed pass")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--cache-dir", type=Path, default=ROOT / "runs" / "cache")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        folder = args.dataset or _tiny_dataset(Path(tmp) / "tiny_coarse")
        hw = (args.image_hw[0], args.image_hw[1])
        t0 = time.perf_counter()
        dm = VelocityDataModule(paths=[str(folder)], image_hw=list(hw), cache_dir=str(args.cache_dir), val_fraction=0.0)
        dm.setup("fit")
        setup_s = time.perf_counter() - t0
        cached = dm.train_set
        png = PngItems(folder, hw)
        n = len(cached)
        rng = np.random.default_rng(args.seed)
        x_c, y_c = cached[0]
        x_p, y_p = png[int(cached.indices[0])]
        assert torch.allclose(x_c, x_p, atol=1e-6) and torch.equal(y_c, y_p), "cache and PNG paths disagree"
        cache_rates, png_rates = [], []
        for _ in range(args.repeats):
            order = rng.integers(0, n, size=min(args.items, n))
            png_rates.append(_rate(png, cached.indices[order]))
            cache_rates.append(_rate(cached, order))
        c, p = statistics.median(cache_rates), statistics.median(png_rates)
        print(
            f"dataset {folder}: {n} frames, image_hw {list(hw)}, hash {dm.dataset_hash}, "
            f"setup (validate + cache build/open) {setup_s:.2f} s"
        )
        print(f"cache  samples/s: median {c:9.1f}  (runs {[round(r) for r in cache_rates]})")
        print(f"png    samples/s: median {p:9.1f}  (runs {[round(r) for r in png_rates]})")
        print(f"ratio cache/png: {c / p:.1f}x")


if __name__ == "__main__":
    main()
