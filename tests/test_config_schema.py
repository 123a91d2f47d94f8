"""servonet.config_utils.as_schema: a composed (typed) node and its plain copy give the same schema instance."""

from dataclasses import asdict

import pytest
from omegaconf import OmegaConf

from conftest import compose_app
from servonet.config_utils import as_schema
from servonet.control import ControlConfig
from servonet.errors import ConfigError
from servonet.evaluation.config import SamplingConfig
from servonet.sim.config import SimCameraConfig, SimRobotConfig
from servonet.sim.world_config import WorldConfig

NODES = [
    ("world", WorldConfig),
    ("control", ControlConfig),
    ("robot", SimRobotConfig),
    ("camera", SimCameraConfig),
    ("sampling", SamplingConfig),
]


@pytest.mark.parametrize(("key", "schema"), NODES)
def test_a_typed_node_builds_the_same_instance_as_its_plain_copy(key, schema):
    """The typed path (a node Hydra composed against the schema) against the merge of a plain dict."""
    cfg = compose_app("evaluate", ["world=varied", "control.ema_alpha=0.25", "camera.noise_std=1.5"])
    node = cfg[key]
    assert OmegaConf.get_type(node) is schema  # what the fast path keys on
    typed = as_schema(node, schema)
    plain = as_schema(OmegaConf.to_container(node, resolve=True), schema)
    assert isinstance(typed, schema) and asdict(typed) == asdict(plain)
    assert as_schema(node, schema) is not typed  # a fresh instance per call: nothing shared between episodes


def test_a_typed_node_out_of_range_is_refused_naming_the_field():
    cfg = compose_app("evaluate", ["control.ema_alpha=1.5"])  # composes: the range is the schema's __post_init__
    with pytest.raises(ConfigError, match="ema_alpha"):
        as_schema(cfg.control, ControlConfig)
    with pytest.raises(ConfigError, match="ema_alpha"):
        as_schema(OmegaConf.to_container(cfg.control), ControlConfig)


def test_a_node_typed_as_another_schema_still_merges_and_fails_on_its_keys():
    cfg = compose_app("evaluate", [])
    with pytest.raises(ConfigError, match="SimRobotConfig"):
        as_schema(cfg.control, SimRobotConfig)


def test_a_typed_node_is_built_without_a_merge(monkeypatch):
    """The typed path skips the merge (the evaluation builds every rig's nodes per episode: ~0.1 s each merged)."""
    cfg = compose_app("evaluate", ["world=varied"])

    def no_merge(*args, **kwargs):
        raise AssertionError("merged")

    monkeypatch.setattr(OmegaConf, "merge", no_merge)
    assert isinstance(as_schema(cfg.world, WorldConfig), WorldConfig)
    with pytest.raises(ConfigError, match="merged"):  # a plain dict still goes through the merge
        as_schema(OmegaConf.to_container(cfg.world, resolve=True), WorldConfig)
