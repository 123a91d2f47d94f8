"""Every option of every config group composes and passes validation; a typo in a key fails at composition.

The matrix is read from conf/ itself, so a new root config or group option is
covered without touching this file. Each composed row is also validated
(``validate_config``: every schema's range check), so no shipped option or demo
preset is falsely refused (the "unsafe setting" rows in tests/faults check the refusals).
"""

from __future__ import annotations

import functools
import shutil
from pathlib import Path
from typing import cast

import pytest
import yaml
from hydra import compose, initialize_config_dir
from hydra.core.config_store import ConfigStore
from hydra.core.global_hydra import GlobalHydra
from hydra.errors import HydraException
from omegaconf import OmegaConf, open_dict
from omegaconf.errors import OmegaConfBaseException

from servonet.conf import CONF_DIR
from servonet.config_utils import validate_config
from servonet.schemas import register_all

CONF = CONF_DIR
# The values a root leaves mandatory (``???``), given as a user would, so that its composed config validates.
MANDATORY = {
    "servo": ["policy.coarse=/nonexistent/policy"],
    "evaluate": ["policy.coarse=/nonexistent/policy"],
    "export": ["checkpoint=x.ckpt", "out=x"],
    "calibrate": ["policy=x"],
    "data_tools": ["cmd=check", "dir=x"],
}
# Groups whose nodes are `_target_` specs for Lightning/Hydra objects or sweeper
# settings: deliberately untyped (the instantiated class validates them).
UNTYPED_GROUPS = {"trainer", "logger", "callbacks", "hparams_search", "launcher"}


def _root_configs() -> list[str]:
    return sorted(p.stem for p in CONF.glob("*.yaml"))


def _group_options() -> dict[str, list[str]]:
    return {
        d.name: sorted(p.stem for p in d.glob("*.yaml"))
        for d in sorted(CONF.iterdir())
        if d.is_dir() and d.name != "hydra" and any(d.glob("*.yaml"))
    }


def _defaults(root: str) -> list:
    return yaml.safe_load((CONF / f"{root}.yaml").read_text()).get("defaults", [])


def _group_defaults(root: str) -> dict[str, str | list[str] | None]:
    """``{group: the option the root's defaults list selects}`` for the groups of conf/ it uses."""
    chosen = {}
    for entry in _defaults(root):
        if isinstance(entry, dict):
            ((key, option),) = entry.items()
            group = key.replace("override ", "").replace("optional ", "").strip("/")
            if group in _group_options():
                chosen[group] = option
    return chosen


def _groups_used_by(root: str) -> list[str]:
    return list(_group_defaults(root))


MATRIX = [
    (root, group, option)
    for root in _root_configs()
    for group in _groups_used_by(root)
    for option in _group_options()[group]
]


def _compose(conf_dir: Path, root: str, overrides: list[str], with_hydra: bool = False):
    register_all()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(conf_dir), version_base="1.3"):
        return compose(config_name=root, overrides=overrides, return_hydra_config=with_hydra)


def _compose_row(root: str, overrides: list[str]):
    """``root`` composed with its mandatory values, ``overrides`` and Hydra's node; its app config validated."""
    cfg = _compose(CONF, root, [*MANDATORY.get(root, []), *overrides], with_hydra=True)
    app = cfg.copy()
    with open_dict(app):
        del app["hydra"]
    validate_config(app)  # no false refusal: the ranges accept what conf/ ships
    return cfg


def _choices_and_body(cfg) -> tuple[dict, dict]:
    """Hydra's record of the group options chosen (hydra's own groups left out), and the app's config."""
    body = cast(dict, OmegaConf.to_container(cfg, resolve=False))
    hydra = body.pop("hydra")
    choices = {g: o for g, o in hydra["runtime"]["choices"].items() if g != "hydra" and not g.startswith("hydra/")}
    return choices, body


def _plugins(cfg) -> tuple:
    """Hydra's sweeper and launcher nodes (what a sweep preset or a launcher option changes)."""
    return OmegaConf.to_container(cfg.hydra.sweeper), OmegaConf.to_container(cfg.hydra.launcher)


@functools.cache
def _plain(root: str) -> tuple[dict, dict, tuple]:
    """Choices, body and plugins of the root composed with its mandatory values only, once per root.

    Callers must not mutate them.
    """
    cfg = _compose_row(root, [])
    return (*_choices_and_body(cfg), _plugins(cfg))


def test_the_matrix_is_not_empty():
    assert len(_root_configs()) >= 8
    assert len(MATRIX) >= 30


@pytest.mark.parametrize("root", _root_configs())
def test_every_root_config_composes(root):
    choices, body, _ = _plain(root)
    # typed by its schema (the defaults list's first entry): exactly the schema's keys, none dropped or added
    schema = _defaults(root)[0]
    assert schema == f"{root}_schema"
    assert set(body) == set(ConfigStore.instance().load(f"{schema}.yaml").node)
    # every single-option group default is the option hydra chose (list-valued defaults are not recorded)
    single = {g: o for g, o in _group_defaults(root).items() if not isinstance(o, list) and g != "hydra"}
    assert {g: choices[g] for g in single} == single


@pytest.mark.slow  # the exhaustive matrix: every option of every group under every root (~20 s CPU)
@pytest.mark.parametrize(("root", "group", "option"), MATRIX)
def test_every_group_option_composes(root, group, option):
    cfg = _compose_row(root, [f"{group}={option}"])
    choices, body = _choices_and_body(cfg)
    _, plain, plain_plugins = _plain(root)
    assert choices[group] == option
    # the option lands: the config changes unless the option is what the defaults list selects already;
    # a sweep preset or a launcher may change only Hydra's sweeper or launcher node
    default = _group_defaults(root)[group]
    is_default = option == default or default == [option]
    same = body == plain and _plugins(cfg) == plain_plugins
    assert same is is_default


@pytest.mark.parametrize("root", _root_configs())
def test_an_unknown_root_key_fails(root):
    with pytest.raises((HydraException, OmegaConfBaseException)):
        _compose(CONF, root, ["this_key_is_a_typo=1"])


# One root per (group, option) is enough to show the option's schema bites.
TYPED = [
    (group, option, root)
    for (group, option), root in sorted(
        {(group, option): root for root, group, option in reversed(MATRIX) if group not in UNTYPED_GROUPS}.items()
    )
]


@pytest.mark.slow  # a typo injected into every typed group YAML (copies conf/ each time)
@pytest.mark.parametrize(("group", "option", "root"), TYPED)
def test_a_typo_in_a_group_yaml_fails_at_composition(tmp_path, group, option, root):
    conf = tmp_path / "conf"
    shutil.copytree(CONF, conf)
    path = conf / group / f"{option}.yaml"
    path.write_text(path.read_text() + "\nthis_key_is_a_typo: 1\n")
    with pytest.raises((HydraException, OmegaConfBaseException), match="this_key_is_a_typo"):
        _compose(conf, root, [f"{group}={option}"])


PRESETS = sorted(p.stem for p in (CONF / "demo").glob("*.yaml"))


@pytest.mark.parametrize("preset", PRESETS)
def test_every_demo_preset_composes_onto_its_app(preset):
    root = preset.split("_")[0]  # collect_coarse -> collect, train_refine -> train, servo, evaluate
    assert root in _root_configs(), f"conf/demo/{preset}.yaml names no app"
    _, body = _choices_and_body(_compose_row(root, [f"+demo={preset}"]))
    assert body != _plain(root)[1]


def test_the_ibvs_peer_and_the_reference_view_detect_with_the_one_detector_config(tmp_path):
    # conf/detect/die.yaml is the only home of the thresholds: the reference view measured at export
    # (then stored in policy.json and used by the mount calibration) must find the die as IBVS does
    detect = yaml.safe_load((CONF / "detect" / "die.yaml").read_text())
    assert set(detect) == {"value_min", "saturation_max", "min_area_px", "morph_kernel_px"}
    _, export, _ = _plain("export")
    assert export["reference_view"]["detect"] == detect
    ibvs = _compose(CONF, "evaluate", ["baseline=ibvs"]).baselines.ibvs.ibvs
    assert {k: ibvs[k] for k in detect} == detect
    # an edit of that one file reaches both
    conf = tmp_path / "conf"
    shutil.copytree(CONF, conf)
    (conf / "detect" / "die.yaml").write_text(yaml.safe_dump({**detect, "value_min": 150}))
    assert _compose(conf, "export", []).reference_view.detect.value_min == 150
    assert _compose(conf, "evaluate", ["baseline=ibvs"]).baselines.ibvs.ibvs.value_min == 150


def test_the_world_clutter_and_the_pasted_distractors_draw_from_the_one_palette(tmp_path):
    # conf/clutter/palette.yaml is the only home of the colours: the distractors pasted in training must
    # look like the objects of the varied world they stand in for
    from servonet.sim.variation_config import clutter_palette

    palette = yaml.safe_load((CONF / "clutter" / "palette.yaml").read_text())["colours"]
    assert palette == clutter_palette() and len(palette) == 8  # the schemas' default (library use without Hydra)
    assert _plain("collect")[1]["world"]["randomize"]["clutter"]["colours"] == palette
    assert _plain("train")[1]["data"]["augment"]["distractors"]["colours"] == palette
    conf = tmp_path / "conf"
    shutil.copytree(CONF, conf)
    (conf / "clutter" / "palette.yaml").write_text(yaml.safe_dump({"colours": [[0.5, 0.5, 0.5]]}))
    assert _compose(conf, "collect", []).world.randomize.clutter.colours == [[0.5, 0.5, 0.5]]  # an edit reaches both
    assert _compose(conf, "train", []).data.augment.distractors.colours == [[0.5, 0.5, 0.5]]
