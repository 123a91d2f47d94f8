"""Baselines with their own policies and control in one evaluation (issue 12: heads and laws side by side)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from omegaconf import OmegaConf

from conftest import compose_app, make_tiny_checkpoint
from servonet.errors import ConfigError, PolicyError
from servonet.evaluation.baselines import BaselineConfig, PolicyPathsConfig
from servonet.evaluation.plan import EpisodePlan, control_for, named_baselines
from servonet.evaluation.runner import evaluate

SIDE_BY_SIDE = "baseline=[two_network,two_network_fk,offset_head,ibvs]"


def test_each_baseline_gets_its_own_control_and_the_scenario_still_holds():
    cfg = compose_app("evaluate", [SIDE_BY_SIDE, "scenario=[start_y,start_z300_nodls]", "out=x"])
    named = named_baselines(cfg)
    assert {label: key for label, (key, _) in named.items()} == {
        "two-network": "two_network",
        "two-network fk_height image-yaw image-xy": "two_network_fk",
        "offset head": "offset_head",
        "IBVS": "ibvs",
    }
    start_y, nodls = (OmegaConf.to_object(cfg.scenarios[s]) for s in ("start_y", "start_z300_nodls"))
    fast = control_for(cfg, start_y, named["two-network fk_height image-yaw image-xy"][1])
    assert (fast.direction_law, fast.offset.min_linear_mm_s, fast.offset.gain_per_s) == ("fk_height", 20.0, 5.0)
    assert fast.image_yaw.enabled and fast.image_yaw.detect == control_for(cfg, start_y, None).image_yaw.detect
    assert fast.image_xy.enabled and offset_uses_it(cfg, start_y, named)
    assert fast.dt_s == pytest.approx(1 / 30, rel=1e-5) and fast.dls is True
    offset = control_for(cfg, start_y, named["offset head"][1])  # the same law's settings (its defaults list)
    assert (offset.offset.min_linear_mm_s, offset.switching.rise_after_push_to_mm) == (20.0, 90.0)
    assert (offset.offset.presence_fraction, offset.offset.presence_above_mm) == (0.25, 10.0)  # its own rule
    assert (fast.offset.presence_fraction, fast.offset.presence_above_mm) == (0.5, 5.0)
    for label in ("two-network", "IBVS"):  # the root control: the thesis law
        ctl = control_for(cfg, start_y, named[label][1])
        assert (ctl.direction_law, ctl.dt_s, ctl.offset.min_linear_mm_s) == ("gains", 0.05, 0.0)
        assert not ctl.image_yaw.enabled and not ctl.image_xy.enabled
    # the scenario's condition is merged after the baseline's: the plain inverse for every baseline
    both = BaselineConfig(kind="two_network", control={"dls": True, "direction_law": "fk_height"})
    assert control_for(cfg, nodls, both).dls is False and control_for(cfg, nodls, both).direction_law == "fk_height"
    with pytest.raises(ConfigError, match=r"baseline control overrides .*direction_laww"):
        control_for(cfg, start_y, BaselineConfig(kind="two_network", control={"direction_laww": "gains"}))
    with pytest.raises(ConfigError, match=r"ControlConfig\.direction_law='fk'"):
        control_for(cfg, start_y, BaselineConfig(kind="two_network", control={"direction_law": "fk"}))


def offset_uses_it(cfg, scenario, named) -> bool:
    """The offset preset inherits the fast law's image xy (its defaults list)."""
    return control_for(cfg, scenario, named["offset head"][1]).image_xy.enabled


def test_bad_baseline_policies_and_labels_are_refused_before_motion(tiny_policies):
    with pytest.raises(ConfigError, match="the ibvs kind drives no policy"):
        BaselineConfig(kind="ibvs", policy=PolicyPathsConfig(coarse="x"))
    with pytest.raises(ConfigError, match="share the label 'IBVS'"):
        named_baselines(
            compose_app("evaluate", ["baseline=[ibvs,two_network]", "baselines.two_network.label=IBVS", "out=x"])
        )
    with pytest.raises(ConfigError, match=r"baselines\.ibvs\.label='a\+b': use letters"):
        named_baselines(compose_app("evaluate", ["baseline=ibvs", "baselines.ibvs.label=a+b", "out=x"]))
    root = [f"policy.coarse={tiny_policies.coarse}", f"policy.refine={tiny_policies.refine}", "out=x"]
    with pytest.raises(
        PolicyError,
        match=r"'offset head' drives offset-head policies, but its coarse policy \(policy\.coarse=.*\) has the "
        r"direction head",
    ):
        EpisodePlan(compose_app("evaluate", [*root, SIDE_BY_SIDE])).load_policies()
    with pytest.raises(ConfigError, match=r"BaselineConfig.head='offsett' is not one of"):
        BaselineConfig(kind="two_network", head="offsett")
    swapped = f"baselines.offset_head.policy.coarse={tiny_policies.refine}"
    with pytest.raises(ConfigError, match=r"baselines\.offset_head\.policy\.coarse=.* is a refine policy"):
        EpisodePlan(compose_app("evaluate", [*root, SIDE_BY_SIDE, swapped])).load_policies()
    unset = EpisodePlan(compose_app("evaluate", ["baseline=[two_network_fk]", "out=x"]))
    with pytest.raises(ConfigError, match=r"policy\.coarse is not set; give policy\.coarse=DIR"):
        unset.load_policies()


@pytest.mark.slow  # closed-loop episodes of two coarse policies
def test_a_baseline_drives_its_own_policy_under_its_own_control(tiny_policies, tiny_coarse_dataset, tmp_path):
    """The root coarse descends straight; a baseline's own coarse drifts +x at 0.3 mm per mm of descent, at 20 mm/s."""
    import torch

    from servonet.deploy import export_policy

    ckpt = make_tiny_checkpoint(tmp_path / "train" / "checkpoints" / "best.ckpt", 1.0, 5)
    state = torch.load(ckpt, weights_only=False)
    bias = max(k for k in state["state_dict"] if k.startswith("net.head.") and k.endswith(".bias"))
    state["state_dict"][bias] = torch.tensor([0.3, 0.0, -1.0, 0.0, 0.0, 0.0])
    torch.save(state, ckpt)
    drift = tmp_path / "drift"
    export_policy(ckpt, drift, role="coarse", dataset=tiny_coarse_dataset, frames=6)
    out = tmp_path / "eval"
    cfg = compose_app(
        "evaluate",
        [
            f"policy.coarse={tiny_policies.coarse}",
            "baseline=coarse_only",
            "+baseline@baselines.drift=coarse_only",  # a second coarse-only row, its own policy and speed
            "baselines.drift.label=drift",
            f"baselines.drift.policy.coarse={drift}",
            "+baselines.drift.control.gains={coarse: {linear_mm_s: 20.0}}",
            "episodes=2",
            "scenarios.nominal.start_poses=[[255.0,0.0,60.0,0.0,90.0,0.0]]",
            "control.gains.coarse.linear_mm_s=40",
            "max_duration_s=10",
            "progress=false",
            "mlflow.enabled=false",
            f"out={out}",
        ],
    )
    report = evaluate(cfg, command="test")
    assert set(report["by_baseline"]) == {"coarse-only", "drift"}
    assert report["policies"] == {
        "coarse": str(tiny_policies.coarse),
        "refine": None,
        "drift.coarse": str(drift),
    }
    assert set(report["policies_loaded"]) == {"coarse", "drift.coarse"}
    assert report["baseline_control"] == {"drift": {"gains": {"coarse": {"linear_mm_s": 20.0}}}}
    rows = pd.read_csv(out / "episodes.csv")
    for label, lateral_per_mm, speed in (("coarse-only", 0.0, 40.0), ("drift", 0.3, 20.0)):
        g = rows[rows["baseline"] == label]
        assert g["stop_reason"].isin(["reached", "arrived_off_target"]).all()  # down to z_a (blind nets)
        descent = g["start_z"] - g["final_z_mm"]
        assert np.allclose((g["final_x_mm"] - g["start_x"]) / descent, lateral_per_mm, atol=0.05)
        # EMA and the first ticks aside, the path runs at the baseline's speed
        assert np.allclose(g["path_length_mm"] / g["duration_s"], speed, rtol=0.15)
    assert json.loads((out / "report.json").read_text())["policies_loaded"]["drift.coarse"]["source"] == str(drift)
