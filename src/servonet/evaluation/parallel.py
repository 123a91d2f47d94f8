"""Where evaluation episodes run: this process, ``workers`` local processes, or a Ray cluster.

Every episode is independent (:class:`servonet.evaluation.plan.EpisodePlan`: a fresh rig
each), so the episodes are shared out to

* ``workers: 1``: this process, in report order;
* ``workers: N`` (simulated rig only, as :func:`servonet.data.recorders.resolve_workers`
  decides for collection): N spawned processes, each building the plan from the resolved
  config and keeping its policies loaded;
* ``ray.address: auto | ray://host:10001 | local``: one Ray actor per worker
  (``workers`` of them; ``local`` starts a Ray on this machine).

Rows come back in report order whichever finishes first, so the report equals a serial one.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any

from omegaconf import DictConfig, OmegaConf

from servonet.data.recorders import resolve_workers, simulated_rig
from servonet.errors import ConfigError

__all__ = ["check_workers", "run_episodes"]

Task = tuple[str, str, int]
_PLAN: Any = None  # the worker process's EpisodePlan


def _resolved(cfg: DictConfig) -> DictConfig:
    """A copy with every interpolation resolved (``${now:...}`` once, here) and the schemas kept, to pickle."""
    copy = cfg.copy()
    OmegaConf.resolve(copy)
    return copy


def _init_worker(cfg: DictConfig, threads: int) -> None:
    """Worker process: builds the episode plan once (policies load on first use)."""
    global _PLAN
    os.environ.setdefault("LP_NUM_THREADS", str(threads))  # Mesa llvmpipe render threads per worker
    import torch

    from servonet.evaluation.plan import EpisodePlan

    torch.set_num_threads(threads)
    _PLAN = EpisodePlan(cfg)


def _run_task(task: Task) -> dict:
    return _PLAN.episode(task)


def _in_order(futures: dict[Future, int], n: int, on_row: Callable[[dict], None]) -> list[dict]:
    """Waits for every future; ``on_row`` as each finishes; rows by task index."""
    rows: list[dict | None] = [None] * n
    pending = set(futures)
    while pending:
        finished, pending = wait(pending, return_when=FIRST_COMPLETED)
        for fut in finished:
            row = fut.result()
            rows[futures[fut]] = row
            on_row(row)
    return [r for r in rows if r is not None]


def _local_pool(cfg: DictConfig, tasks: list[Task], workers: int, on_row: Callable[[dict], None]) -> list[dict]:
    threads = max(1, (len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1) // workers)
    ctx = mp.get_context("spawn")  # GL contexts do not survive a fork
    with ProcessPoolExecutor(
        workers, mp_context=ctx, initializer=_init_worker, initargs=(_resolved(cfg), threads)
    ) as pool:
        futures = {pool.submit(_run_task, t): k for k, t in enumerate(tasks)}
        return _in_order(futures, len(tasks), on_row)


def _ray(cfg: DictConfig, tasks: list[Task], workers: int, on_row: Callable[[dict], None]) -> list[dict]:
    try:
        import ray
    except ImportError:
        raise ConfigError(
            f"ray.address={cfg.ray.address}: ray is not installed; pip install 'servonet[cluster]'"
        ) from None
    address = None if cfg.ray.address == "local" else str(cfg.ray.address)
    started = not ray.is_initialized()
    if started:
        local = {"num_cpus": cfg.ray.num_cpus, "include_dashboard": False} if address is None else {}
        ray.init(address=address, log_to_driver=False, **local)

    @ray.remote(num_cpus=float(cfg.ray.cpus_per_worker))
    class _Worker:
        def __init__(self, plan_cfg: DictConfig):
            _init_worker(plan_cfg, max(1, int(cfg.ray.cpus_per_worker)))

        def run(self, task: Task) -> dict:
            return _run_task(task)

    plan_cfg = _resolved(cfg)
    actors = [_Worker.remote(plan_cfg) for _ in range(workers)]  # type: ignore[attr-defined]  # ray.remote's class
    try:
        refs = {actors[k % workers].run.remote(t): k for k, t in enumerate(tasks)}
        rows: list[dict | None] = [None] * len(tasks)
        pending = list(refs)
        while pending:
            finished, pending = ray.wait(pending, num_returns=1)
            row = ray.get(finished[0])
            rows[refs[finished[0]]] = row
            on_row(row)
        return [r for r in rows if r is not None]
    finally:
        for actor in actors:
            ray.kill(actor)
        if started:
            ray.shutdown()


def check_workers(cfg: DictConfig) -> None:
    """Refuses ``workers`` / ``ray.address`` that the rig cannot run, before anything is written or loaded.

    Raises:
        ConfigError: ``workers`` < 1, or > 1 (or Ray) with a real robot, camera or force sensor.
    """
    if cfg.ray.address and not simulated_rig(cfg):
        raise ConfigError(
            f"ray.address={cfg.ray.address} needs a simulated rig (robot=sim camera=sim): a real rig has one arm"
        )
    resolve_workers(cfg, 1)


def run_episodes(cfg: DictConfig, plan: Any, tasks: list[Task], on_row: Callable[[dict], None]) -> list[dict]:
    """The report rows of ``tasks``, in that order, run where ``cfg.workers`` / ``cfg.ray.address`` say.

    Args:
        cfg: the composed ``evaluate`` config.
        plan: this process's :class:`~servonet.evaluation.plan.EpisodePlan` (the serial path).
        tasks: ``(scenario, baseline label, index)`` in report order.
        on_row: called with each row as it finishes (progress).

    Raises:
        ConfigError: ``workers`` > 1 (or Ray) with a real robot, camera or force sensor.
    """
    check_workers(cfg)
    workers = resolve_workers(cfg, len(tasks)) if tasks else 1
    if cfg.ray.address:
        return _ray(cfg, tasks, workers, on_row)
    if workers == 1:
        rows = []
        for t in tasks:
            rows.append(plan.episode(t))
            on_row(rows[-1])
        return rows
    return _local_pool(cfg, tasks, workers, on_row)
