"""Session-wide fixtures shared by every test area.

Datasets: ``tiny_coarse_dataset`` and ``tiny_refine_dataset`` are
real sim collections (2 x 2 cells, fast MoveLin), made once per session.

Test lanes: a test that uses one of ``HEAVY_FIXTURES`` (real collections, a trained
or exported CNN, an MLflow store, the protocol twin moving in real time) is marked
``slow`` here, at collection; tests that are slow for another reason carry
``@pytest.mark.slow`` themselves (longer than ~2 s, or an exhaustive config-composition matrix:
the fast lane keeps one composition and one typo check per app). ``scripts/test.sh --fast`` runs
``-m "not slow"``; CI runs everything.
"""

from __future__ import annotations

import hashlib
import logging
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pytest
from omegaconf import DictConfig

from servonet.conf import CONF_DIR

if TYPE_CHECKING:
    from servonet.twin import Twin

# 2 x 2 cells; fast MoveLin so each trajectory is ~1.5 s of sim time (~45 frames); two recording
# processes (the refine fixture leaves workers on auto).
TINY_COARSE_OVERRIDES = [
    "grid=coarse",
    "grid.rows=2",
    "grid.cols=2",
    "grid.speed_mm_s=120",
    "progress=false",
    "fsync=false",
    "workers=2",
]
# 2 x 2 cells of the refine grid (z 40 -> 17), ~1.2 s each (~35 frames).
TINY_REFINE_OVERRIDES = [
    "grid=refine",
    "grid.rows=2",
    "grid.cols=2",
    "grid.speed_mm_s=20",
    "progress=false",
    "fsync=false",
]


# Session fixtures that cost seconds (collections, training, export, MLflow store) or that run
# in real time (the twin): every test using one, directly or through another fixture, is slow.
HEAVY_FIXTURES = frozenset(
    {
        "tiny_coarse_dataset",
        "tiny_refine_dataset",
        "tiny_train_dataset",
        "tiny_checkpoint",
        "tiny_policies",
        "deploy_mlflow_uri",
        "two_sweeps",
        "start_twin",
    }
)


# A test module that marks itself slow as a whole (``pytestmark = pytest.mark.slow`` or a list that starts
# with it) is not even imported by the fast lane: its imports (torch, lightning, mlflow, onnx) cost seconds.
_WHOLLY_SLOW = re.compile(r"^pytestmark = \[?pytest\.mark\.slow\b", re.MULTILINE)


def pytest_ignore_collect(collection_path: Path, config: pytest.Config) -> bool | None:
    """Under ``-m "not slow"``, skips the test modules marked slow as a whole (read as text, not imported)."""
    if config.getoption("markexpr") != "not slow" or collection_path.suffix != ".py":
        return None
    if not collection_path.name.startswith("test_"):
        return None
    return True if _WHOLLY_SLOW.search(collection_path.read_text()) else None


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Marks ``slow`` every test whose fixture closure holds a heavy fixture."""
    for item in items:
        if HEAVY_FIXTURES.intersection(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.slow)


# A test not marked slow whose call takes longer than this is listed at the end of the run,
# so the fast lane (scripts/test.sh --fast, under 60 s) stays fast as tests are added.
FAST_LANE_CALL_BUDGET_S = 3.0
_over_budget: list[tuple[float, str]] = []


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    """Remembers fast-lane tests whose call went over ``FAST_LANE_CALL_BUDGET_S``."""
    if report.when == "call" and "slow" not in report.keywords and report.duration > FAST_LANE_CALL_BUDGET_S:
        _over_budget.append((report.duration, report.nodeid))


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    """Lists them (mark them ``@pytest.mark.slow`` or make them faster)."""
    if _over_budget:
        terminalreporter.section(f"not marked slow, call over {FAST_LANE_CALL_BUDGET_S:g} s (fast-lane budget)")
        for duration, nodeid in sorted(_over_budget, reverse=True):
            terminalreporter.write_line(f"{duration:6.2f} s  {nodeid}")


@pytest.fixture(autouse=True)
def _root_logger_restored():
    """Gives the root logger back its handlers and level after each test.

    A Hydra app run in-process (``run_train_cli``, ``main()``) configures the root logger with a handler on
    that test's captured stdout; left there, a later log line from any thread (a twin's control loop
    noting a client gone) goes to the closed capture file and prints a "Logging error" into the run.
    """
    root = logging.getLogger()
    handlers, level = list(root.handlers), root.level
    yield
    for handler in list(root.handlers):
        if handler not in handlers and type(handler).__module__ != "_pytest.logging":  # pytest's: per phase
            root.removeHandler(handler)
            handler.close()
    root.setLevel(level)


def compose_app(config_name: str, overrides: list[str]) -> DictConfig:
    """Composes ``conf/<config_name>.yaml`` with overrides (schemas registered)."""
    from hydra import compose, initialize_config_dir

    from servonet.schemas import register_all

    register_all()
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        return compose(config_name, overrides=overrides)


def file_digests(folder: Path) -> dict[str, str]:
    """SHA-1 of every file under ``folder`` (to assert that something left it untouched)."""
    return {str(p): hashlib.sha1(p.read_bytes()).hexdigest() for p in sorted(Path(folder).rglob("*")) if p.is_file()}


def collect_tiny(out: Path, overrides: list[str]) -> Path:
    """Runs a collection into ``out`` with ``overrides`` and returns the folder."""
    from servonet.data.collect import collect

    return collect(compose_app("collect", [*overrides, f"out={out}"]))


@pytest.fixture(scope="session")
def tiny_coarse_dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A complete coarse dataset folder: 2 x 2 cells, 120 mm/s, 640x480 frames (~180 frames)."""
    return collect_tiny(tmp_path_factory.mktemp("tiny_coarse") / "dataset", TINY_COARSE_OVERRIDES)


@pytest.fixture(scope="session")
def tiny_refine_dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A complete refine dataset folder: 2 x 2 cells from z 40 at 20 mm/s (~140 frames)."""
    return collect_tiny(tmp_path_factory.mktemp("tiny_refine") / "dataset", TINY_REFINE_OVERRIDES)


@pytest.fixture
def start_twin():
    """``start_twin(*overrides) -> servonet.twin.Twin``: an in-process protocol twin.

    On free loopback ports (``port=0``, no MJPEG unless ``mjpeg_port=0`` is passed); closed at teardown.
    """
    from contextlib import ExitStack

    from servonet.twin import open_twin

    with ExitStack() as stack:

        def start(*overrides: str) -> Twin:
            cfg = compose_app("twin", ["port=0", "mjpeg_port=null", *overrides])
            return stack.enter_context(open_twin(cfg))

        yield start


# ---------------------------------------------------------------- control / deploy
TINY_POLICY_HW = [48, 64]


def make_tiny_checkpoint(path: Path, down_bias: float, seed: int) -> Path:
    """A VelocityRegressor-format checkpoint of a tiny CNN, next to a metrics.json.

    Its output is a small image-dependent term plus a constant bias ``[0, 0, -down_bias, 0, 0, 0]``
    (so a servo run with it descends whatever it sees).
    """
    import json

    import torch

    from servonet.models import VelocityCNN

    torch.manual_seed(seed)
    hp: dict[str, Any] = {
        "model": {"conv_filters": [4, 8, 8], "kernel_size": 3, "dense_units": 16, "dropout": 0.0},
        "input_hw": TINY_POLICY_HW,
        "optim": {"lr": 1e-3},
    }
    net = VelocityCNN(**hp["model"], input_hw=hp["input_hw"])
    with torch.no_grad():
        out = net.head[-1]
        out.weight.mul_(0.05)
        out.bias.copy_(torch.tensor([0.0, 0.0, -down_bias, 0.0, 0.0, 0.0]))
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"state_dict": {f"net.{k}": v for k, v in net.state_dict().items()}, "hyper_parameters": hp}, path)
    (path.parent.parent / "metrics.json").write_text(
        json.dumps({"val": {"val_mae": 0.5}, "meta": {"kind": "coarse", "dataset_hash": f"tiny{seed}"}})
    )
    return path


@pytest.fixture(scope="session")
def tiny_policies(tmp_path_factory, tiny_coarse_dataset):
    """Exported tiny coarse + refine policy folders (parity checked on real sim frames).

    Returns an object with ``.coarse`` / ``.refine`` (policy folders, Path) and
    ``.checkpoints`` ({role: ckpt Path}). Both networks point mostly straight down.
    """
    from types import SimpleNamespace

    from servonet.deploy import export_policy

    root = tmp_path_factory.mktemp("tiny_policies")
    folders, ckpts = {}, {}
    for seed, role in enumerate(("coarse", "refine")):
        ckpts[role] = make_tiny_checkpoint(root / f"train_{role}" / "checkpoints" / "best.ckpt", 1.0, seed)
        folders[role] = root / role
        export_policy(ckpts[role], folders[role], role=role, dataset=tiny_coarse_dataset, frames=6)
    return SimpleNamespace(coarse=folders["coarse"], refine=folders["refine"], checkpoints=ckpts)


# ---------------------------------------------------------------- training
# A 2 x 2 coarse collection with 40 mm cells: its four linear directions lie ~13° apart
# (10 mm cells: ~3°, below what a seconds-long CPU training resolves).
TINY_TRAIN_DATA_OVERRIDES = [*TINY_COARSE_OVERRIDES, "grid.step_mm=40"]
# The small CNN at 48x64, 12 epochs; frame split (held-out frames of seen trajectories).
TINY_TRAIN_OVERRIDES = [
    "model=small",
    "data.image_hw=[48,64]",
    "data.split=frame",
    "trainer.max_epochs=12",
    "torch_threads=1",
    "~callbacks.progress_bar",
    "trainer.enable_model_summary=false",
]


@pytest.fixture(scope="session")
def tiny_train_dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A complete coarse dataset folder: 2 x 2 cells 40 mm apart, 120 mm/s (~240 frames)."""
    return collect_tiny(tmp_path_factory.mktemp("tiny_train") / "dataset", TINY_TRAIN_DATA_OVERRIDES)


# Trainings of a second or two for the tests of what surrounds training (tracking, sweeps, launchers,
# notebooks, the MLflow UI): tiny input, one thread, two batches, no bar, plots or system metrics.
QUICK_TRAIN_OVERRIDES = [
    "data.image_hw=[48,64]",
    "torch_threads=1",
    "~callbacks.progress_bar",
    "trainer.enable_model_summary=false",
    "plots.enabled=false",
    "trainer.limit_train_batches=2",
    "trainer.limit_val_batches=1",
    "system_metrics_s=null",
]


def quick_train_args(checkpoint: Any, tracking_uri: str, *more: str) -> list[str]:
    """``servonet-train`` overrides: ``checkpoint``'s dataset and cache, ``tracking_uri``, quick settings, ``more``."""
    data = [f"data.paths=[{checkpoint.dataset_dir}]", f"data.cache_dir={checkpoint.cache_dir}"]
    return [*data, f"logger.tracking_uri={tracking_uri}", *QUICK_TRAIN_OVERRIDES, *more]


def run_train_cli(monkeypatch: pytest.MonkeyPatch, *args: str) -> None:
    """Runs ``servonet-train ARGS`` in this process (Hydra's basic launcher runs ``-m`` jobs in sequence)."""
    import sys

    from servonet.cli.train import main

    monkeypatch.setattr(sys, "argv", ["servonet-train", *args])
    main()


@pytest.fixture(scope="session")
def tiny_checkpoint(tmp_path_factory, tiny_train_dataset):
    """The small CNN trained by ``servonet.training.train`` on ``tiny_train_dataset``, tracked in MLflow.

    Returns an object with ``.path`` (best .ckpt), ``.out_dir`` (run folder with metrics.json,
    config.yaml, plots/), ``.dataset_dir``, ``.cache_dir``, ``.tracking_uri``, ``.run_id``,
    ``.val_loss`` (returned by train) and ``.cfg`` (the composed config).
    """
    import json
    from types import SimpleNamespace

    from servonet.training import train

    root = tmp_path_factory.mktemp("tiny_checkpoint")
    uri = f"sqlite:///{root / 'mlflow.db'}"
    cfg = compose_app(
        "train",
        [
            *TINY_TRAIN_OVERRIDES,
            f"data.paths=[{tiny_train_dataset}]",
            f"data.cache_dir={root / 'cache'}",
            f"out_dir={root / 'run'}",
            f"logger.tracking_uri={uri}",
        ],
    )
    val_loss = train(cfg)
    (path,) = (root / "run" / "checkpoints").glob("best-*.ckpt")
    record = json.loads((root / "run" / "metrics.json").read_text())
    return SimpleNamespace(
        path=path,
        out_dir=root / "run",
        dataset_dir=tiny_train_dataset,
        cache_dir=root / "cache",
        tracking_uri=uri,
        run_id=record["mlflow_run_id"],
        val_loss=val_loss,
        cfg=cfg,
    )


@pytest.fixture(scope="session")
def two_sweeps(tmp_path_factory, tiny_checkpoint):
    """One MLflow store with two sweeps of ``tiny_checkpoint``'s data, 3 epochs per run, run once per session.

    First a one-point sweep (``model.dense_units=8``), then the thesis capacity ladder
    (``hparams_search=capacity``, 4 runs): what the tests that read sweeps back (the capacity tags,
    the compare notebook, the MLflow UI) look at. Returns an object with ``.uri`` (the store) and
    ``.capacity_dir`` (the capacity sweep's Hydra folder). Readers must not write to the store.
    """
    from types import SimpleNamespace

    root = tmp_path_factory.mktemp("two_sweeps")
    uri = f"sqlite:///{root / 'store' / 'mlflow.db'}"
    common = quick_train_args(tiny_checkpoint, uri, "trainer.max_epochs=3")
    with pytest.MonkeyPatch.context() as monkeypatch:
        run_train_cli(monkeypatch, "-m", "model.dense_units=8", *common, f"hydra.sweep.dir={root / 'other'}")
        run_train_cli(monkeypatch, "-m", "hparams_search=capacity", *common, f"hydra.sweep.dir={root / 'capacity'}")
    return SimpleNamespace(uri=uri, capacity_dir=root / "capacity")


@pytest.fixture
def free_port():
    """``free_port() -> int``: a TCP port on 127.0.0.1 that was free a moment ago."""
    import socket

    def pick() -> int:
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            return s.getsockname()[1]

    return pick


@pytest.fixture(scope="session")
def deploy_mlflow_uri(tmp_path_factory: pytest.TempPathFactory) -> str:
    """One sqlite MLflow store for the control/deploy tests (creating a store costs seconds)."""
    return f"sqlite:///{tmp_path_factory.mktemp('deploy_mlflow') / 'mlflow.db'}"
