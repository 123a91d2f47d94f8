"""Who records the trajectories: the rig in this process, or a pool of simulated rigs.

Recording in simulation is CPU-bound (render, PNG encode, IK), so on the sim
``servonet-collect`` runs ``workers`` processes, each with its own world, rig
and GL context, and feeds them trajectories in plan order. Results come back
in plan order whatever order they finish in, so the coordinator commits
exactly what a serial collection would: every trajectory starts from the base
pose at rest, and the simulation is deterministic. A real rig has one arm, so
it is always recorded in this process (:class:`LocalRecorder`).

Workers are spawned, not forked (GL state does not survive a fork), ignore
Ctrl-C (the coordinator stops them), and exit by themselves when the
coordinator dies: they check between frames and while waiting for work, so a
``kill -9`` of the collection leaves no orphan writing into the folder.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
import signal
from collections.abc import Callable, Iterator
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from servonet.config_utils import as_schema
from servonet.data.config import GridConfig
from servonet.data.grid import Trajectory
from servonet.data.record import describe_rig, record_trajectory
from servonet.errors import ConfigError, DatasetError
from servonet.rig import open_rig

__all__ = ["Recorded", "LocalRecorder", "PoolRecorder", "open_recorder", "resolve_workers", "simulated_rig"]

_SIMULATED = {"robot": ("sim",), "camera": ("sim",), "force_sensor": ("none", "sim")}
_POLL_S = 0.1  # coordinator: progress/liveness poll while waiting for results, s
_ORPHAN_CHECK_S = 0.5  # worker: how often an idle worker checks that the coordinator lives, s
_JOIN_S = 10.0  # coordinator: wait for workers to exit before terminating them, s


@dataclass(frozen=True)
class Recorded:
    """A trajectory recorded into its stage folder.

    Attributes:
        trajectory: the plan entry.
        n_frames: frames in the stage.
        variation: the world drawn for it (sim, ``Variation.as_dict``; None on hardware).
    """

    trajectory: Trajectory
    n_frames: int
    variation: dict | None


def simulated_rig(cfg: DictConfig) -> bool:
    """True when the robot, camera and force sensor are all simulated (parallel workers are allowed)."""
    return all(str(OmegaConf.select(cfg, f"{key}.kind", default="none")) in kinds for key, kinds in _SIMULATED.items())


def _available_cores() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def resolve_workers(cfg: DictConfig, n_trajectories: int) -> int:
    """Number of recording processes for ``cfg.workers`` and the trajectories left.

    ``workers: null`` (auto) is one per available core on a simulated rig and
    1 on hardware; never more than there are trajectories.

    Raises:
        ConfigError: ``workers`` < 1, or > 1 with a real robot, camera or force sensor.
    """
    requested = cfg.workers
    simulated = simulated_rig(cfg)
    if requested is None:
        requested = _available_cores() if simulated else 1
    if requested < 1:
        raise ConfigError(f"workers={requested}: must be >= 1 (or null for auto)")
    if requested > 1 and not simulated:
        raise ConfigError(
            f"workers={requested} needs a simulated rig (robot=sim camera=sim, no real force sensor): "
            "a real rig has one arm. Use workers=1 or leave workers unset."
        )
    return max(1, min(int(requested), n_trajectories))


class LocalRecorder:
    """Records on one rig opened in this process (hardware, or ``workers=1``).

    Args:
        cfg: the collection config.
        stage_of: stage folder of a trajectory.
    """

    def __init__(self, cfg: DictConfig, stage_of: Callable[[Trajectory], Path]):
        self.cfg = cfg
        self.grid: GridConfig = as_schema(cfg.grid, GridConfig)
        self._stage_of = stage_of
        self._stack = ExitStack()
        try:
            self.rig = self._stack.enter_context(open_rig(cfg))
            self.rig.robot.activate_and_home()
        except BaseException:
            self._stack.close()
            raise
        self.description = describe_rig(self.rig)

    def record(self, plan: list[Trajectory], progress: Callable[[int], None]) -> Iterator[Recorded]:
        """Records ``plan`` in order; ``progress(frames recorded so far)`` after each frame."""
        count = 0

        def tick() -> None:
            nonlocal count
            count += 1
            progress(count)

        for traj in plan:
            n, variation = record_trajectory(self.rig, self.cfg, self.grid, traj, self._stage_of(traj), tick)
            yield Recorded(traj, n, variation)

    def close(self) -> None:
        """Stops the robot and closes the rig (safe to call twice)."""
        self._stack.close()


def _worker_main(
    container: dict, tasks: Any, results: Any, frames: Any, parent_pid: int, render_threads: int
) -> None:  # multiprocessing queues and a shared counter
    """A recording process: opens its rig, then records trajectories until told to stop."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ.setdefault("LP_NUM_THREADS", str(render_threads))  # Mesa llvmpipe threads per worker
    name = mp.current_process().name
    current = None

    def exit_if_orphaned() -> None:
        if os.getppid() != parent_pid:
            os._exit(1)

    def tick() -> None:
        exit_if_orphaned()
        with frames.get_lock():
            frames.value += 1

    try:
        cfg = OmegaConf.create(container)
        grid = as_schema(cfg.grid, GridConfig)
        with open_rig(cfg) as rig:
            rig.robot.activate_and_home()
            results.put(("ready", name, describe_rig(rig)))
            while True:
                try:
                    item = tasks.get(timeout=_ORPHAN_CHECK_S)
                except queue.Empty:
                    exit_if_orphaned()
                    continue
                if item is None:
                    return
                current, stage = item
                n, variation = record_trajectory(rig, cfg, grid, current, Path(stage), tick)
                results.put(("done", current.trajectory, n, variation))
                current = None
    except BaseException as exc:  # noqa: BLE001 - reported to the coordinator, which stops the pool
        where = "opening the rig" if current is None else f"trajectory {current.trajectory}"
        results.put(("error", name, where, f"{type(exc).__name__}: {exc}"))


class PoolRecorder:
    """Records on ``workers`` simulated rigs in spawned processes.

    Args:
        cfg: the collection config (resolved and sent to each worker).
        stage_of: stage folder of a trajectory.
        workers: number of processes (>= 2).
    """

    def __init__(self, cfg: DictConfig, stage_of: Callable[[Trajectory], Path], workers: int):
        ctx = mp.get_context("spawn")
        self._stage_of = stage_of
        self._frames = ctx.Value("q", 0)
        self._tasks = ctx.Queue()
        self._results = ctx.Queue()
        container = OmegaConf.to_container(cfg, resolve=True)
        render_threads = max(1, _available_cores() // workers)
        self._procs = [
            ctx.Process(
                target=_worker_main,
                name=f"servonet-collect-{i}",
                daemon=True,
                args=(container, self._tasks, self._results, self._frames, os.getpid(), render_threads),
            )
            for i in range(workers)
        ]
        self._finished = False  # every trajectory came back: workers exit by themselves
        try:
            for proc in self._procs:
                proc.start()
            ready = [self._next_message(lambda: None) for _ in self._procs]
        except BaseException:
            self.close()
            raise
        for msg in ready:
            if msg[0] != "ready":
                self.close()
                raise DatasetError(f"collection worker {msg[1]} failed while {msg[2]}: {msg[3]}")
        self.description = ready[0][2]

    def _next_message(self, on_wait: Callable[[], None]) -> tuple:
        """The next worker message; ``on_wait()`` every poll; raises if a worker died."""
        while True:
            try:
                return self._results.get(timeout=_POLL_S)
            except queue.Empty:
                on_wait()
            for proc in self._procs:
                if proc.exitcode is not None and proc.exitcode != 0:
                    raise DatasetError(
                        f"collection worker {proc.name} died (exit code {proc.exitcode}); "
                        "rerun the same command to resume"
                    )
            if not any(proc.is_alive() for proc in self._procs):
                try:  # a last message may have arrived while they exited
                    return self._results.get(timeout=_POLL_S)
                except queue.Empty:
                    raise DatasetError(
                        "every collection worker has exited with trajectories left; rerun the same command to resume"
                    ) from None

    def record(self, plan: list[Trajectory], progress: Callable[[int], None]) -> Iterator[Recorded]:
        """Records ``plan``, yielding in plan order; ``progress(frames recorded so far)`` while waiting."""
        by_id = {t.trajectory: t for t in plan}
        for traj in plan:
            self._tasks.put((traj, str(self._stage_of(traj))))
        for _ in self._procs:
            self._tasks.put(None)
        finished: dict[int, Recorded] = {}
        for traj in plan:
            while traj.trajectory not in finished:
                msg = self._next_message(lambda: progress(self._frames.value))
                if msg[0] == "error":
                    raise DatasetError(f"collection worker {msg[1]} failed in {msg[2]}: {msg[3]}")
                _, tid, n, variation = msg
                finished[tid] = Recorded(by_id[tid], n, variation)
            progress(self._frames.value)
            yield finished.pop(traj.trajectory)
        self._finished = True

    def close(self) -> None:
        """Lets workers that finished the plan exit, terminates the rest (safe to call twice)."""
        for proc in self._procs:
            if proc.pid is not None and self._finished:
                proc.join(timeout=_JOIN_S)
            if proc.is_alive():
                proc.terminate()
                proc.join(timeout=_JOIN_S)
            if proc.is_alive():
                proc.kill()
                proc.join()
        self._tasks.cancel_join_thread()
        self._tasks.close()
        self._results.close()


def open_recorder(
    cfg: DictConfig, stage_of: Callable[[Trajectory], Path], workers: int
) -> LocalRecorder | PoolRecorder:
    """:class:`LocalRecorder` for one worker, else :class:`PoolRecorder` (close it when done)."""
    return LocalRecorder(cfg, stage_of) if workers == 1 else PoolRecorder(cfg, stage_of, workers)
