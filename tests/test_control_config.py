"""servonet-servo / servonet-export configs compose, agree with the schemas, and reject typos."""

import re

import pytest
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf
from omegaconf.errors import ConfigAttributeError

from conftest import compose_app
from servonet.control import ControlConfig


def test_control_yaml_matches_the_schema_defaults():
    cfg = compose_app("servo", ["policy.coarse=x"])
    assert OmegaConf.to_object(cfg.control) == ControlConfig()


@pytest.mark.parametrize(
    "overrides",
    [
        ["robot=sim", "camera=sim", "force_sensor=none"],
        ["force_sensor=sim", "events=push"],
        ["robot=meca500", "camera=usb", "force_sensor=bota", "~world"],
    ],
)
def test_servo_groups_compose(overrides):
    cfg = compose_app("servo", ["policy.coarse=x", *overrides])
    assert cfg.robot.kind and cfg.camera.kind and cfg.force_sensor.kind


def test_dls_key_drives_control_dls():
    assert compose_app("servo", ["policy.coarse=x", "dls=false"]).control.dls is False


@pytest.mark.parametrize(
    ("app", "bad", "schema"),
    [
        ("servo", "control.safety.kappa_hardstop=1", "SafetyConfig"),
        ("servo", "control.admittance.dampingg=[1]", "AdmittanceConfig"),
        ("servo", "events.pushes.0.force=1", "PushEvent"),
        ("export", "parity.frame=3", "ParityConfig"),
    ],
)
def test_typos_fail_at_composition(app, bad, schema):
    base = ["policy.coarse=x"] if app == "servo" else ["checkpoint=a", "out=b"]
    if "events.pushes" in bad:
        base.append("events=push")
    path, _ = bad.split("=")
    with pytest.raises(ConfigCompositionException, match=f"^Could not override '{re.escape(path)}'") as failed:
        compose_app(app, [*base, bad])
    # the typed schema is what refused the key
    assert isinstance(failed.value.__cause__, ConfigAttributeError)
    assert str(failed.value.__cause__).startswith(f"Key '{path.split('.')[-1]}' not in '{schema}'")


def test_servo_refuses_a_policy_in_the_wrong_slot(tiny_policies, tmp_path):
    from servonet.apps.servo import servo
    from servonet.errors import PolicyError

    cfg = compose_app("servo", [f"policy.coarse={tiny_policies.refine}", f"out={tmp_path}"])
    with pytest.raises(PolicyError, match="is a refine policy"):
        servo(cfg)
