"""servonet-evaluate: config composition, scenario events, the report, placements files, MLflow."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf

from conftest import compose_app
from servonet.conf import CONF_DIR
from servonet.errors import ConfigError
from servonet.evaluation.plan import control_for
from servonet.evaluation.runner import evaluate

CONF = CONF_DIR
SCENARIOS = sorted(p.stem for p in (CONF / "scenario").glob("*.yaml"))
# options that select several scenarios (their defaults list)
GROUPS = {
    p.stem: set(OmegaConf.load(p).defaults) for p in (CONF / "scenario").glob("*.yaml") if "defaults" in p.read_text()
}
BASELINES = sorted(p.stem for p in (CONF / "baseline").glob("*.yaml"))
# short episodes: start at z = 100, 40 mm/s
FAST = ["control.gains.coarse.linear_mm_s=40", "progress=false"]


@pytest.mark.slow  # composes every scenario with every baseline
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_every_scenario_and_baseline_composes(scenario):
    cfg = compose_app("evaluate", [f"scenario={scenario}", "baseline=all", "out=x"])
    assert list(cfg.baselines) == ["two_network", "coarse_only", "ibvs"]
    assert set(cfg.scenarios) == GROUPS.get(scenario, {scenario})
    assert set(BASELINES) == {"all", "two_network", "coarse_only", "ibvs", "two_network_fk", "offset_head"}


def test_typos_fail_at_composition():
    for bad in (
        "scenarios.nominal.start_pose=[[1,2,3,4,5,6]]",
        "baselines.ibvs.ibvs.gain_zeroo=1",
        "sampling.regon.x_mm=[1,2]",
    ):
        with pytest.raises(ConfigCompositionException):
            compose_app("evaluate", ["baseline=ibvs", bad, "out=x"])


def test_robustness_selects_one_scenario_per_factor_and_all():
    from servonet.sim.variation_config import FACTORS

    cfg = compose_app("evaluate", ["scenario=robustness", "out=x"])
    assert sorted(cfg.scenarios) == sorted([f"vary_{f}" for f in FACTORS] + ["vary_all"])
    with pytest.raises(ConfigError, match=r"ScenarioConfig.vary\[0\]='lite' is not one of"):
        OmegaConf.to_object(compose_app("evaluate", ["scenarios.nominal.vary=[lite]", "out=x"]).scenarios.nominal)


def test_scenario_control_overrides_are_typed():
    cfg = compose_app("evaluate", ["scenario=[start_z300_dls,start_z300_nodls]", "out=x"])

    nodls = OmegaConf.to_object(cfg.scenarios.start_z300_nodls)
    dls = OmegaConf.to_object(cfg.scenarios.start_z300_dls)
    assert control_for(cfg, nodls).dls is False and control_for(cfg, dls).dls is True
    assert control_for(cfg, nodls).damping == cfg.control.damping
    nodls.control = {"dlss": False}
    with pytest.raises(ConfigError, match="dlss"):
        control_for(cfg, nodls)


@pytest.mark.slow  # closed-loop episodes and an MLflow store
def test_evaluate_ibvs_scenarios_report_and_mlflow(tmp_path):
    out = tmp_path / "eval"
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    start = "[[255.0,0.0,100.0,0.0,90.0,0.0]]"
    cfg = compose_app(
        "evaluate",
        [
            "baseline=ibvs",
            "scenario=[nominal,moving_die,push,blank]",
            "episodes=2",
            f"out={out}",
            f"mlflow.tracking_uri={uri}",
            *(f"scenarios.{s}.start_poses={start}" for s in ("nominal", "moving_die", "push", "blank")),
            "scenarios.moving_die.die_moves.0.t_s=0.5",
            "scenarios.push.pushes.0.t_start_s=0.3",
            "scenarios.push.pushes.0.t_end_s=1.3",
            "scenarios.blank.max_duration_s=2",
            *FAST,
        ],
    )
    report = evaluate(cfg, command="test")
    on_disk = json.loads((out / "report.json").read_text())
    assert on_disk["episodes"] == 8 and on_disk["baseline"] == "IBVS"
    assert set(on_disk["final_error_mm"]) == {"median", "p95", "max"}
    assert on_disk["success_rate"] == 1.0 and on_disk["final_error_mm"]["max"] < 0.5
    assert report["plots"] == ["error_hist.png", "final_positions.png", "scenario_bars.png"]
    assert "| IBVS | moving_die | 2 | 100.0 % |" in (out / "report.md").read_text()
    rows = pd.read_csv(out / "episodes.csv")
    g = {s: rows[rows["scenario"] == s] for s in rows["scenario"].unique()}
    moved = np.hypot(
        g["moving_die"]["die_final_x_mm"] - g["moving_die"]["die_x"],
        g["moving_die"]["die_final_y_mm"] - g["moving_die"]["die_y"],
    )
    assert (moved > 1.0).all() and (moved <= 25 + 1e-9).all()  # 10-25 mm, less where clipped into the region
    assert (g["moving_die"]["final_error_mm"] < 0.5).all()  # it followed the die
    assert (g["push"]["admittance_steps"] > 0).all() and (g["nominal"]["admittance_steps"] == 0).all()
    assert (g["push"]["path_length_mm"] > g["nominal"]["path_length_mm"].max()).all()
    assert (g["blank"]["max_travel_mm"] < 1e-6).all() and g["blank"]["final_error_mm"].isna().all()
    # every scenario wrote its placements; the same file replays the same episodes
    assert sorted(p.name for p in out.glob("placements_*.csv")) == [f"placements_{s}.csv" for s in sorted(g)]
    again = compose_app(
        "evaluate",
        [
            "baseline=ibvs",
            f"placements={out / 'placements_nominal.csv'}",
            f"scenarios.nominal.start_poses={start}",
            f"out={tmp_path / 'again'}",
            "mlflow.enabled=false",
            *FAST,
        ],
    )
    replay = evaluate(again)
    assert replay["episodes"] == 2
    assert replay["final_error_mm"]["max"] == pytest.approx(on_disk["groups"][0]["final_error_mm"]["max"], abs=1e-9)
    from mlflow.tracking import MlflowClient

    client = MlflowClient(uri)
    (run,) = client.search_runs([client.get_experiment_by_name("servonet-evaluate").experiment_id])
    assert run.data.metrics["success_rate"] == 1.0
    assert run.data.metrics["IBVS/push/success_rate"] == 1.0
    assert run.info.run_id == (out / "mlflow_run_id.txt").read_text().strip()
    # artifacts next to the sqlite file (runs/mlartifacts by default), never ./mlruns in the tree
    assert run.info.artifact_uri.startswith((tmp_path / "mlartifacts").as_uri())
    assert "report.json" in [f.path for f in client.list_artifacts(run.info.run_id)]


@pytest.mark.slow  # IBVS episodes under two factors on the sim rig
def test_each_episode_draws_its_world_from_the_placement_seed(tmp_path):
    """IBVS under the light and mount factors: every row's world replays from its placement's seed.

    Only the scenario's factor is drawn, and the report has a row per scenario with IBVS's failures.
    """
    from servonet.sim.variation import draw_variation
    from servonet.sim.variation_config import RandomizeConfig

    out = tmp_path / "eval"
    start = "[[255.0,0.0,100.0,0.0,90.0,0.0]]"
    cfg = compose_app(
        "evaluate",
        [
            "baseline=ibvs",
            "scenario=[vary_light,vary_mount]",
            "episodes=3",
            f"out={out}",
            "mlflow.enabled=false",
            "max_duration_s=20",
            *(f"scenarios.{s}.start_poses={start}" for s in ("vary_light", "vary_mount")),
            "scenarios.vary_mount.calibrate_mount=false",  # IBVS taught in the nominal cell (see below)
            *FAST,
        ],
    )
    evaluate(cfg)
    rows = pd.read_csv(out / "episodes.csv")
    assert len(rows) == 6
    for _, row in rows.iterrows():
        factor = row["scenario"].removeprefix("vary_")
        only = RandomizeConfig()
        getattr(only, factor).enabled = True
        assert json.loads(row["world"]) == json.loads(json.dumps(draw_variation(only, int(row["seed"])).as_dict()))
    md = (out / "report.md").read_text()
    assert "## By scenario" in md and "| vary_light | " in md and "| vary_mount | " in md
    # uncalibrated, the mount error is not known to IBVS (taught on the nominal mount): it centres the die in
    # a tilted, shifted view, off by up to ~27 mm (lens to die top at z_a) x tan(tilt) + the lateral lens
    # offset (calibrated, its teach sees the mount: tests/test_mount_calibration.py)
    mount = rows[rows["scenario"] == "vary_mount"]
    drawn = [json.loads(w)["mount"] for w in mount["world"]]
    bound = np.array([27.0 * np.tan(np.radians(d["tilt_deg"])) + np.hypot(*d["offset_mm"][1:]) for d in drawn])
    reached = mount["reached"].astype(bool).to_numpy()
    errors = mount["final_error_mm"].to_numpy()
    assert reached.all() and np.all(errors < bound + 0.3) and errors.max() > 0.4


def test_cli_compares_networks_and_rejects_bad_placements(tiny_policies, tmp_path):
    out = tmp_path / "cli"
    cmd = [
        sys.executable,
        "-m",
        "servonet.cli.evaluate",
        f"policy.coarse={tiny_policies.coarse}",
        f"policy.refine={tiny_policies.refine}",
        "baseline=[two_network,coarse_only]",
        "episodes=2",
        f"out={out}",
        "mlflow.enabled=false",
        "scenarios.nominal.start_poses=[[255.0,0.0,60.0,0.0,90.0,0.0]]",
        "max_duration_s=5",
        *FAST,
    ]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    report = json.loads((out / "report.json").read_text())
    assert report["baseline"] == "two-network" and set(report["by_baseline"]) == {"two-network", "coarse-only"}
    assert report["episodes"] == 2 and "| coarse-only | nominal | 2 |" in res.stdout
    rows = pd.read_csv(out / "episodes.csv")
    assert (rows.loc[rows["baseline"] == "two-network", "refine_steps"] > 0).any()
    assert (rows.loc[rows["baseline"] == "coarse-only", "refine_steps"] == 0).all()
    bad = tmp_path / "bad.csv"
    bad.write_text("die_x,die_y,die_yaw,start_x,start_y\n255,0,0,255,0\n")
    res = subprocess.run([*cmd, f"placements={bad}"], capture_output=True, text=True, timeout=300)
    assert res.returncode != 0 and "missing columns ['start_z']" in res.stderr


@pytest.mark.slow  # composes every demo preset onto its app
@pytest.mark.parametrize(
    ("app", "preset", "extra"),
    [
        ("collect", "collect_coarse", ["grid=coarse", "out=x"]),
        ("collect", "collect_refine", ["grid=refine", "out=x"]),
        ("collect", "collect_coarse_low", ["grid=coarse", "out=x"]),
        ("train", "train_coarse", ["data.paths=[x]"]),
        ("train", "train_refine", ["data.paths=[x]"]),
        ("servo", "servo", ["policy.coarse=x", "out=x"]),
        ("evaluate", "evaluate", ["out=x"]),
    ],
)
def test_demo_presets_compose(app, preset, extra):
    """scripts/demo.sh's sizes live in conf/demo; each preset composes with its app."""
    cfg = compose_app(app, [f"+demo={preset}", *extra])
    if preset == "evaluate":
        assert cfg.episodes >= 50 and cfg.baselines.two_network.episodes is None  # the issue: >= 50 episodes
        assert set(cfg.baselines) == {"two_network", "two_network_fk", "coarse_only", "ibvs"}
        assert cfg.baselines.two_network_fk.episodes is None and list(cfg.scenarios) == ["start_y"]
    if preset.startswith("collect"):
        assert cfg.grid.rows * cfg.grid.cols >= (100 if preset == "collect_refine" else 52)  # full grids or more
    script = (CONF.parent / "scripts" / "demo.sh").read_text()
    assert f"+demo={preset}" in script or (preset.startswith("train_") and "+demo=train_$role" in script)
