"""Fault rows 'unsafe setting'.

Every setting that protects the hardware is range-checked by its
schema, and refused before anything moves (before the rig opens), with one line and exit code 2.
The converse, no false refusal (every shipped group option and demo preset validates), is checked
on each row of tests/test_configs.py's composition matrix.
"""

from __future__ import annotations

import re

import pytest
from faultlib import assert_one_line_error, run_cli

from conftest import compose_app
from servonet.config_utils import validate_config
from servonet.errors import ConfigError

SERVO = ["policy.coarse=/nonexistent/policy"]  # a valid config then fails later, at Policy.load

# (override, the schema field the refusal names); each was accepted before the schemas had ranges.
UNSAFE_SERVO = [
    ("control.safety.speed_limit_fraction=5", "SafetyConfig.speed_limit_fraction"),  # 4.2x the joint limits
    ("control.safety.speed_limit_fraction=0", "SafetyConfig.speed_limit_fraction"),
    ("control.ema_alpha=2", "ControlConfig.ema_alpha"),
    ("control.ema_alpha=0", "ControlConfig.ema_alpha"),
    ("control.dt_s=0", "ControlConfig.dt_s"),
    ("control.dt_s=-0.05", "ControlConfig.dt_s"),
    ("control.vel_timeout_periods=100", "vel_timeout_periods * dt_s"),  # 5 s watchdog: the Meca500 takes <= 1 s
    ("control.vel_timeout_periods=0.5", "ControlConfig.vel_timeout_periods"),  # the arm would stop between ticks
    ("control.damping=-0.03", "ControlConfig.damping"),
    ("control.gains.coarse.linear_mm_s=5000", "GainConfig.linear_mm_s"),  # past the arm's 1000 mm/s
    ("control.gains.refine.linear_mm_s=-5", "GainConfig.linear_mm_s"),
    ("control.gains.coarse.angular_deg_s=400", "GainConfig.angular_deg_s"),  # past the arm's 300 deg/s
    ("control.admittance.max_linear_mm_s=1e6", "AdmittanceConfig.max_linear_mm_s"),
    ("control.admittance.damping=[0,100,100,100,100,100]", "AdmittanceConfig.damping"),
    (
        "control.admittance.sensor_to_ee=[[1.0,0.0,0.0],[0.0,1.0,0.0],[0.0,0.0,-1.0]]",
        "AdmittanceConfig.sensor_to_ee",
    ),  # a mirror
    ("control.safety.joint_margin_deg=-1", "SafetyConfig.joint_margin_deg"),
    ("control.safety.kappa_hard_stop=10", "SafetyConfig.kappa_hard_stop"),  # below kappa_decelerate = 60
    ("control.safety.stale_frame_periods=1000", "SafetyConfig.stale_frame_periods"),  # a 50 s old frame
    ("control.safety.z_floor_margin_mm=-5", "SafetyConfig.z_floor_margin_mm"),
    ("control.max_steps=0", "ControlConfig.max_steps"),
    ("start_timeout_s=0", "ServoConfig.start_timeout_s"),
    ("robot.vel_timeout_s=5", "SimRobotConfig.vel_timeout_s"),
    ("robot.joint_vel_limit_percent=150", "SimRobotConfig.joint_vel_limit_percent"),
    ("robot.joint_accel_deg_s2=[600,600,720,1200,1200,-1]", "SimRobotConfig.joint_accel_deg_s2"),
]
UNSAFE_HARDWARE = [  # refused before mecademicpy connects: no robot needed
    (["robot=meca500", "robot.vel_timeout_s=5"], "Meca500Config.vel_timeout_s"),
    (["robot=meca500", "robot.vel_timeout_s=0"], "Meca500Config.vel_timeout_s"),
    (["robot=meca500", "robot.joint_vel_limit_percent=150"], "Meca500Config.joint_vel_limit_percent"),
    (["robot=meca500", "robot.cart_lin_vel_mm_s=5000"], "Meca500Config.cart_lin_vel_mm_s"),
    (["camera=usb", "camera.max_frame_age_s=0"], "UsbCameraConfig.max_frame_age_s"),
    (["force_sensor=bota", "force_sensor.max_frame_age_s=-1"], "BotaConfig.max_frame_age_s"),
]
UNSAFE_OTHER_APPS = [
    ("collect", ["grid.speed_mm_s=5000"], "GridConfig.speed_mm_s"),  # MoveLin faster than the arm allows
    ("collect", ["move_timeout_s=0"], "CollectConfig.move_timeout_s"),
    ("collect", ["robot.cart_lin_vel_mm_s=0"], "SimRobotConfig.cart_lin_vel_mm_s"),
    ("twin", ["monitoring_interval_s=5"], "TwinConfig.monitoring_interval_s"),
    ("twin", ["jpeg_quality=0"], "TwinConfig.jpeg_quality"),
    ("twin", ["port=70000"], "TwinConfig.port"),
]


# The fast lane (scripts/test.sh --fast) keeps the rows as filed (and one per group); every other
# row composes a whole app config (~0.5 s each on a loaded 2-core machine) and runs in the full lane.
FAST_ROWS = {
    "control.safety.speed_limit_fraction=5",
    "control.ema_alpha=2",
    "control.vel_timeout_periods=100",
    "robot=meca500 robot.vel_timeout_s=5",
    "collect grid.speed_mm_s=5000",
    "twin port=70000",
}


def _lanes(cases: list, ids: list[str]) -> list:
    """``cases`` as pytest params with ``ids``; those not in ``FAST_ROWS`` marked slow."""
    return [
        pytest.param(*case, id=name, marks=() if name in FAST_ROWS else pytest.mark.slow)
        for case, name in zip(cases, ids, strict=True)
    ]


def test_every_fast_row_names_a_row():
    """A misspelt FAST_ROWS entry would quietly move its row out of the fast lane."""
    ids = [o for o, _ in UNSAFE_SERVO] + [" ".join(o) for o, _ in UNSAFE_HARDWARE]
    ids += [f"{a} {o[0]}" for a, o, _ in UNSAFE_OTHER_APPS]
    assert set(ids) >= FAST_ROWS, FAST_ROWS - set(ids)


@pytest.fixture
def no_rig(monkeypatch):
    """Fails the test if anything opens a rig (i.e. could move the arm)."""

    def refuse(cfg):
        raise AssertionError("the rig was opened: a setting out of range got past validation")

    monkeypatch.setattr("servonet.rig.open_rig", refuse)


@pytest.mark.parametrize(("override", "field"), _lanes(UNSAFE_SERVO, [o for o, _ in UNSAFE_SERVO]))
def test_unsafe_servo_setting_is_refused_before_the_rig_opens(override, field, no_rig, tmp_path):
    from servonet.apps.servo import servo

    cfg = compose_app("servo", [*SERVO, override, f"out={tmp_path / 'run'}"])
    with pytest.raises(ConfigError, match=re.escape(field)):
        servo(cfg)
    assert not (tmp_path / "run").exists()  # nothing written either


@pytest.mark.parametrize(("overrides", "field"), _lanes(UNSAFE_HARDWARE, [" ".join(o) for o, _ in UNSAFE_HARDWARE]))
def test_unsafe_hardware_setting_is_refused_before_connecting(overrides, field, no_rig, tmp_path):
    from servonet.apps.servo import servo

    cfg = compose_app("servo", [*SERVO, *overrides, f"out={tmp_path / 'run'}"])
    with pytest.raises(ConfigError, match=field):
        servo(cfg)


@pytest.mark.parametrize(
    ("app", "overrides", "field"), _lanes(UNSAFE_OTHER_APPS, [f"{a} {o[0]}" for a, o, _ in UNSAFE_OTHER_APPS])
)
def test_unsafe_collect_and_twin_settings_are_refused(app, overrides, field, tmp_path):
    with pytest.raises(ConfigError, match=field):
        validate_config(compose_app(app, [*overrides, f"out={tmp_path}"] if app == "collect" else overrides))


def test_collect_refuses_a_too_fast_grid_before_recording(monkeypatch, tmp_path):
    from servonet.data import collect as collect_module

    monkeypatch.setattr(collect_module, "open_recorder", lambda *a: pytest.fail("recording started"))
    with pytest.raises(ConfigError, match=r"GridConfig\.speed_mm_s"):
        collect_module.collect(compose_app("collect", ["grid.speed_mm_s=5000", f"out={tmp_path / 'ds'}"]))
    assert not (tmp_path / "ds").exists()


@pytest.mark.slow
def test_cli_refuses_an_unsafe_setting_with_one_line_and_exit_2(tmp_path):
    res = run_cli(
        "servo", *SERVO, "control.safety.speed_limit_fraction=5", f"out={tmp_path / 'run'}", tmp_path=tmp_path
    )
    message = assert_one_line_error(res, "ConfigError", "SafetyConfig.speed_limit_fraction=5.0 is out of range")
    assert "(0, 1]" in message and res.returncode == 2
    assert not (tmp_path / "run").exists()


def test_a_hardware_node_resolves_its_interpolations_where_it_sits():
    """``servonet-servo robot=meca500`` failed before connecting: ``${paths.root_dir}`` lost its context."""
    from servonet.config_utils import as_schema
    from servonet.hardware.config import Meca500Config

    cfg = compose_app("servo", [*SERVO, "robot=meca500", "paths.root_dir=/data/runs"])
    assert as_schema(cfg.robot, Meca500Config).target_snapshot_dir == "/data/runs/operator"


def test_open_twin_validates_its_own_settings_before_serving():
    """The monitoring-interval check moved from TwinServer into TwinConfig: the library path still refuses it."""
    from servonet.twin import open_twin

    with (
        pytest.raises(ConfigError, match=r"TwinConfig\.monitoring_interval_s"),
        open_twin(compose_app("twin", ["port=0", "mjpeg_port=null", "monitoring_interval_s=5"])),
    ):
        pass
