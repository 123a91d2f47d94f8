#!/usr/bin/env python
"""Training throughput of the velocity CNN on this machine, and the data pipeline's, in one run.

Usage::

    .venv/bin/python scripts/bench_train.py data.paths=[runs/data/coarse] [more train overrides]
    .venv/bin/python scripts/bench_train.py --steps 20 data.paths=[DIR] model=refine

Positional arguments are ``servonet-train`` overrides (default ``model=coarse`` at
``data.image_hw=[240,320]``, ``data.batch_size=10`` from conf/). Measures, each as
the median over timed batches after warm-up:

* data: samples/s of the train DataLoader reading the decoded uint8 cache (the
  cache is built first if missing; its build time is reported separately);
* train: samples/s of one optimisation step (forward, MSE, backward, Adam) on
  batches already in memory;
* eval: samples/s of a forward pass in eval mode (the validation pass);
* end to end: samples/s of loader + step together.

Then projects one full training on a thesis-size dataset (§6.1: 10221 frames,
80/20 split) for the early-stopping epoch of the thesis (58) and the 100-epoch cap.
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch
import torch.nn.functional as F
from hydra import compose, initialize_config_dir

from servonet.conf import CONF_DIR
from servonet.data import VelocityDataModule
from servonet.models import VelocityRegressor
from servonet.schemas import register_all


def _median_rate(batch_sizes: list[int], seconds: list[float]) -> float:
    return statistics.median(b / s for b, s in zip(batch_sizes, seconds, strict=True))


def main() -> None:
    """Parses the command line, runs the measurement and prints (writes) its results."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("overrides", nargs="*", help="servonet-train overrides, e.g. data.paths=[DIR]")
    parser.add_argument("--steps", type=int, default=10, help="timed batches per measurement")
    parser.add_argument("--warmup", type=int, default=2, help="untimed batches first")
    parser.add_argument("--frames", type=int, default=10221, help="thesis-size dataset, frames (§6.1)")
    parser.add_argument("--val-fraction", type=float, default=0.2, help="thesis 80/20 split")
    parser.add_argument(
        "--epochs", type=int, nargs="+", default=[58, 100], help="epochs to project (thesis: 58, cap 100)"
    )
    args = parser.parse_args()

    register_all()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose("train", overrides=args.overrides)
    if cfg.torch_threads is not None:
        torch.set_num_threads(int(cfg.torch_threads))
    torch.manual_seed(cfg.seed)
    bs = int(cfg.data.batch_size)
    print(
        f"model {list(cfg.model.conv_filters)} / {cfg.model.dense_units}, input {list(cfg.data.image_hw)}, "
        f"batch {bs}, torch threads {torch.get_num_threads()}, dataset {list(cfg.data.paths)}"
    )

    dm = VelocityDataModule(cfg.data)
    t0 = time.perf_counter()
    dm.setup("fit")
    print(f"cache ready (built or opened) in {time.perf_counter() - t0:.2f} s; {len(dm.train_set)} train samples")
    need = args.warmup + args.steps
    if len(dm.train_set) < need * bs:
        raise SystemExit(f"dataset has {len(dm.train_set)} train samples; need {need * bs} (--steps/--warmup)")

    # data pipeline alone: DataLoader over the cache
    sizes, secs, batches = [], [], []
    it = iter(dm.train_dataloader())
    for k in range(need):
        t = time.perf_counter()
        images, labels = next(it)
        dt = time.perf_counter() - t
        batches.append((images, labels))
        if k >= args.warmup:
            sizes.append(len(images))
            secs.append(dt)
    data_sps = _median_rate(sizes, secs)

    model = VelocityRegressor(model=cfg.model, input_hw=cfg.data.image_hw, optim=cfg.optim)
    net = model.net.train()
    optimizer = model.configure_optimizers()["optimizer"]

    def step(images: torch.Tensor, labels: torch.Tensor) -> None:
        optimizer.zero_grad(set_to_none=True)
        F.mse_loss(net(images), labels).backward()
        optimizer.step()

    sizes, secs = [], []
    for k, (images, labels) in enumerate(batches):
        t = time.perf_counter()
        step(images, labels)
        if k >= args.warmup:
            sizes.append(len(images))
            secs.append(time.perf_counter() - t)
    train_sps = _median_rate(sizes, secs)

    net.eval()
    sizes, secs = [], []
    with torch.no_grad():
        for k, (images, _) in enumerate(batches):
            t = time.perf_counter()
            net(images)
            if k >= args.warmup:
                sizes.append(len(images))
                secs.append(time.perf_counter() - t)
    eval_sps = _median_rate(sizes, secs)

    net.train()
    sizes, secs = [], []
    it = iter(dm.train_dataloader())
    for k in range(need):
        t = time.perf_counter()
        images, labels = next(it)
        step(images, labels)
        if k >= args.warmup:
            sizes.append(len(images))
            secs.append(time.perf_counter() - t)
    e2e_sps = _median_rate(sizes, secs)

    print(f"data pipeline (cache -> batches): {data_sps:10.1f} samples/s")
    print(f"train step (fwd+bwd+Adam)       : {train_sps:10.2f} samples/s")
    print(f"eval forward                    : {eval_sps:10.2f} samples/s")
    print(f"end to end (loader + step)      : {e2e_sps:10.2f} samples/s")
    print(f"data / train ratio              : {data_sps / train_sps:10.1f}x  (>1: the loader is not the bottleneck)")
    n_val = round(args.frames * args.val_fraction)
    n_train = args.frames - n_val
    epoch_s = n_train / e2e_sps + n_val / eval_sps
    print(f"projected epoch on {args.frames} frames ({n_train} train / {n_val} val): {epoch_s / 60:.1f} min")
    for epochs in args.epochs:
        print(f"projected full training, {epochs} epochs: {epochs * epoch_s / 3600:.1f} h")


if __name__ == "__main__":
    main()
