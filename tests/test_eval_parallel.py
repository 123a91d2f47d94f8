"""servonet-evaluate workers=N and ray.address=local give the report a serial run gives, on the same seed."""

from __future__ import annotations

import json
import time

import pandas as pd
import pytest

from conftest import compose_app
from servonet.errors import ConfigError
from servonet.evaluation.runner import evaluate

pytestmark = pytest.mark.slow

RUN = [
    "baseline=[two_network,ibvs]",
    "episodes=3",
    "seed=7",
    "scenarios.nominal.start_poses=[[255.0,0.0,60.0,0.0,90.0,0.0]]",
    "max_duration_s=5",
    "control.gains.coarse.linear_mm_s=40",
    "progress=false",
    "mlflow.enabled=false",
]


def _policies(tiny_policies) -> list[str]:
    return [f"policy.coarse={tiny_policies.coarse}", f"policy.refine={tiny_policies.refine}"]


def _evaluate(tiny_policies, out, *extra: str) -> tuple[dict, pd.DataFrame, float]:
    cfg = compose_app(
        "evaluate",
        [f"policy.coarse={tiny_policies.coarse}", f"policy.refine={tiny_policies.refine}", f"out={out}", *RUN, *extra],
    )
    t0 = time.perf_counter()
    report = evaluate(cfg, command="test")
    wall = time.perf_counter() - t0
    return report, pd.read_csv(out / "episodes.csv"), wall


def _same(a: dict, b: dict) -> None:
    assert {k: v for k, v in a.items() if k != "command"} == {k: v for k, v in b.items() if k != "command"}


@pytest.fixture(scope="module")
def serial(tiny_policies, tmp_path_factory) -> tuple[dict, pd.DataFrame, float]:
    """The serial run (``workers=1``, both baselines) that every other run here is compared with."""
    return _evaluate(tiny_policies, tmp_path_factory.mktemp("serial"), "workers=1")


def test_two_workers_give_the_serial_report(serial, tiny_policies, tmp_path, capsys):
    report, rows1, wall1 = serial
    parallel, rows2, wall2 = _evaluate(tiny_policies, tmp_path / "w2", "workers=2")
    pd.testing.assert_frame_equal(rows1, rows2)  # every episode, every metric, same order
    _same(report, parallel)
    assert len(rows1) == 6 and set(report["by_baseline"]) == {"two-network", "IBVS"}
    assert json.loads((tmp_path / "w2" / "report.json").read_text())["by_baseline"] == report["by_baseline"]
    with capsys.disabled():
        print(f"\nevaluate 6 episodes: workers=1 {wall1:.1f} s, workers=2 {wall2:.1f} s, ratio {wall2 / wall1:.2f}")


def test_an_episode_does_not_depend_on_the_ones_before_it(serial, tiny_policies, tmp_path):
    _, rows, _ = serial
    _, alone, _ = _evaluate(tiny_policies, tmp_path / "ibvs", "baseline=ibvs")  # IBVS first, nothing before it
    pd.testing.assert_frame_equal(rows[rows["baseline"] == "IBVS"].reset_index(drop=True), alone)


def test_workers_need_a_simulated_rig(tiny_policies, tmp_path):
    for extra in (["workers=2"], ["ray.address=auto"]):
        cfg = compose_app(
            "evaluate",
            [*_policies(tiny_policies), "robot=meca500", f"out={tmp_path}", *RUN, *extra],
        )
        with pytest.raises(ConfigError, match="simulated rig"):
            evaluate(cfg)


@pytest.mark.timeout(600)
def test_a_local_ray_gives_the_serial_report(serial, tiny_policies, tmp_path):
    pytest.importorskip("ray", reason="ray is the cluster extra (scripts/test.sh installs it)")
    report, rows1, _ = serial
    ray_report, rows2, _ = _evaluate(
        tiny_policies, tmp_path / "ray", "ray.address=local", "ray.num_cpus=2", "workers=2"
    )
    pd.testing.assert_frame_equal(rows1, rows2)
    _same(report, ray_report)
