"""servonet-train configuration: every group option composes, typos fail, thesis numbers hold."""

from __future__ import annotations

import shutil
from pathlib import Path

import lightning as L
import pytest
from hydra import compose, initialize_config_dir
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import ConfigCompositionException
from hydra.utils import instantiate
from omegaconf import OmegaConf

from servonet.conf import CONF_DIR
from servonet.heads import split_model
from servonet.models import VelocityCNN
from servonet.schemas import register_all

GROUPS = ["model", "trainer", "logger", "callbacks", "hparams_search"]


def _compose(overrides: list[str], conf_dir: Path = CONF_DIR, hydra_node: bool = False):
    register_all()
    with initialize_config_dir(config_dir=str(conf_dir), version_base="1.3"):
        return compose("train", overrides=overrides, return_hydra_config=hydra_node)


def _options(group: str) -> list[str]:
    return sorted(p.stem for p in (CONF_DIR / group).glob("*.yaml"))


@pytest.mark.slow  # an exhaustive composition matrix
@pytest.mark.parametrize("group,option", [(g, o) for g in GROUPS for o in _options(g)])
def test_every_group_option_composes(group, option):
    cfg = _compose([f"{group}={option}", "data.paths=[some/dir]"], hydra_node=True)
    assert cfg.hydra.runtime.choices[group] == option
    OmegaConf.resolve(cfg)  # every interpolation resolves
    assert cfg.trainer._target_ == "lightning.Trainer"
    assert cfg.model.conv_filters and cfg.model.dense_units > 0
    for node in cfg.callbacks.values():
        assert isinstance(instantiate(node, **({"dirpath": "x"} if "dirpath" in node else {})), L.Callback)


def test_thesis_architectures_and_defaults():
    cfg = _compose([])
    assert list(cfg.model.conv_filters) == [10, 50, 100, 180, 250] and cfg.model.dense_units == 500
    assert list(cfg.data.image_hw) == [240, 320] and cfg.data.batch_size == 10
    assert cfg.optim.lr == pytest.approx(1e-3) and cfg.trainer.max_epochs == 100
    # one store, resolved once from the absolute root whatever the working directory
    assert cfg.logger.tracking_uri == f"sqlite:///{cfg.paths.root_dir}/mlflow.db"
    assert cfg.paths.root_dir.startswith("/")
    coarse = VelocityCNN(**split_model(cfg.model)[0], input_hw=cfg.data.image_hw)
    # 240×320 after five 2×2 pools: 7×10 px × 250 channels feed the 500-unit layer
    assert coarse.head[1].in_features == 7 * 10 * 250 and coarse.head[1].out_features == 500
    refine = _compose(["model=refine"]).model
    assert list(refine.conv_filters) == [10, 50, 100, 200, 500, 1000] and refine.dense_units == 2000
    net = VelocityCNN(**split_model(refine)[0], input_hw=[240, 320])
    assert net.head[1].in_features == 3 * 5 * 1000 and net.head[-1].out_features == 6


def test_capacity_ladder_rungs_parse_and_end_at_the_coarse_net():
    cfg = _compose(["hparams_search=capacity"], hydra_node=True)
    assert cfg.hydra.runtime.choices.hparams_search == "capacity"  # what servonet.tracking.sweep_tags tags
    (override,) = OverridesParser.create().parse_overrides([f"model={cfg.hydra.sweeper.params.model}"])
    rungs = list(override.sweep_iterator())
    assert len(rungs) == 4
    assert rungs[0] == {"conv_filters": [10], "dense_units": 50}  # thesis §6.1 first attempt
    assert rungs[-1] == {"conv_filters": list(cfg.model.conv_filters), "dense_units": cfg.model.dense_units}
    # conv weights do not depend on the input size: count them at 32×32
    sizes = [
        sum(
            p.numel()
            for p in VelocityCNN(**{**split_model(cfg.model)[0], **r}, input_hw=[32, 32]).features.parameters()
        )
        for r in rungs
    ]
    assert sizes == sorted(sizes)  # conv capacity grows rung by rung


def test_optuna_search_uses_the_optuna_sweeper():
    cfg = _compose(["hparams_search=optuna"], hydra_node=True)
    assert "optuna" in cfg.hydra.sweeper._target_.lower()
    assert set(cfg.hydra.sweeper.params) == {"optim.lr", "model.dropout", "data.batch_size"}
    assert cfg.hydra.sweeper.direction == "minimize"


@pytest.mark.parametrize(
    "override", ["model.dense_unit=16", "optim.learning_rate=0.1", "seeed=1", "plots.dpy=3", "data.batchsize=4"]
)
def test_mistyped_override_fails_at_composition(override):
    with pytest.raises(ConfigCompositionException) as err:
        _compose([override])
    assert override.split("=")[0].split(".")[-1] in str(err.value) + str(err.value.__cause__)


def test_wrong_type_fails_at_composition():
    with pytest.raises(ConfigCompositionException) as err:
        _compose(["model.dense_units=many"])
    assert "dense_units" in str(err.value) + str(err.value.__cause__)


def test_mistyped_key_in_a_yaml_option_fails(tmp_path):
    conf = tmp_path / "conf"
    shutil.copytree(CONF_DIR, conf)
    text = (conf / "model" / "small.yaml").read_text().replace("dense_units:", "dense_unit:")
    (conf / "model" / "typo.yaml").write_text(text)
    with pytest.raises(ConfigCompositionException) as err:
        _compose(["model=typo"], conf_dir=conf)
    assert "dense_unit" in str(err.value) + str(err.value.__cause__)
