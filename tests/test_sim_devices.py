"""Sim clock, camera, force sensor and the rig that wires them."""

import threading
import time

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from hydra.core.config_store import ConfigStore
from hydra.errors import ConfigCompositionException
from omegaconf.errors import ConfigAttributeError

from polling import holds_for, wait_until
from servonet.conf import CONF_DIR
from servonet.devices import Camera, Clock, ForceSensor
from servonet.errors import ConfigError
from servonet.rig import open_rig
from servonet.sim import (
    SimCamera,
    SimCameraConfig,
    SimClock,
    SimForceSensor,
    SimForceSensorConfig,
    SimWorld,
    WorldConfig,
    WrenchSegment,
)
from servonet.sim import config as sim_config


@pytest.fixture(scope="module")
def world():
    w = SimWorld(WorldConfig())
    yield w
    w.close()


def test_clock_substeps_and_scheduled_events():
    clock = SimClock(threading.RLock(), substep_s=0.002)
    assert isinstance(clock, Clock)
    steps, fired = [], []

    class Recorder:
        def step(self, dt_s, t_s):
            steps.append((dt_s, t_s))

    clock.attach(Recorder())
    clock.call_at(0.0105, lambda: fired.append(clock.now()))
    clock.sleep(0.025)
    assert clock.now() == pytest.approx(0.025)
    assert len(steps) == 13 and steps[-1][0] == pytest.approx(0.001)
    assert max(dt for dt, _ in steps) <= 0.002 + 1e-15
    assert fired == [pytest.approx(0.012)]  # first substep boundary at or after 10.5 ms


def test_realtime_sleep_waits_wall_time_and_background_runs_at_wall_rate():
    clock = SimClock(threading.RLock(), substep_s=0.002, realtime=True)
    t = time.monotonic()
    clock.sleep(0.05)
    assert time.monotonic() - t >= 0.05 and clock.now() == pytest.approx(0.05)
    bg = SimClock(threading.RLock(), substep_s=0.002)
    bg.start_background()
    try:
        t0, w0 = bg.now(), time.monotonic()
        time.sleep(0.2)  # the wall-clock window the simulated time is measured against, not a wait
        sim_dt, wall_dt = bg.now() - t0, time.monotonic() - w0
    finally:
        bg.stop_background()
    assert not bg.running_in_background
    assert sim_dt == pytest.approx(wall_dt, abs=0.05)


def test_camera_caches_per_sim_time_and_noise_is_seeded(world):
    clock = SimClock(world.lock, 0.002)
    cam = SimCamera(SimCameraConfig(noise_std=4.0, blur_sigma_px=1.0, seed=7), world, clock)
    assert isinstance(cam, Camera) and cam.size_hw == (480, 640)
    world.place_die(255.0, 0.0, 0.0)
    f0, f0b = cam.read(), cam.read()
    assert f0 is f0b and f0.index == 0 and f0.t_s == 0.0
    clock.sleep(1 / 30)
    f1 = cam.read()
    assert f1.index == 1 and f1.t_s == pytest.approx(1 / 30)
    clean = world.render_endoscope().astype(float)
    noise = f1.image.astype(float) - clean
    assert 2.0 < noise.std() < 6.0  # noise (4) on top of a mild blur
    twin = SimCamera(SimCameraConfig(noise_std=4.0, blur_sigma_px=1.0, seed=7), world, clock)
    assert np.array_equal(twin.read().image, f0.image)  # same scene, same first noise draw
    assert not np.array_equal(f0.image, f1.image)


def test_force_profile_ramp_bias_and_tare():
    clock = SimClock(threading.RLock(), 0.002)
    cfg = SimForceSensorConfig(
        segments=[
            WrenchSegment(t_start_s=1.0, t_end_s=3.0, force_n=[0.0, 0.0, 4.0], torque_nm=[0.1, 0.0, 0.0], ramp_s=0.5)
        ],
        bias_force_n=[0.5, 0.0, 0.0],
    )
    sensor = SimForceSensor(cfg, clock)
    assert isinstance(sensor, ForceSensor)
    expected = {0.5: 0.0, 1.25: 2.0, 2.0: 4.0, 2.75: 2.0, 3.5: 0.0}
    for t, fz in expected.items():
        clock.sleep(t - clock.now())
        w = sensor.read()
        assert w.t_s == pytest.approx(t)
        np.testing.assert_allclose(w.force_n, [0.5, 0.0, fz], atol=1e-9)
        np.testing.assert_allclose(w.torque_nm, [0.1 * fz / 4.0, 0.0, 0.0], atol=1e-9)
    sensor.tare()
    np.testing.assert_allclose(sensor.read().as_vector(), 0.0, atol=1e-12)
    sensor.add_segment(WrenchSegment(t_start_s=4.0, t_end_s=5.0, force_n=[1.0, 2.0, 3.0]))
    clock.sleep(4.5 - clock.now())
    np.testing.assert_allclose(sensor.read().force_n, [1.0, 2.0, 3.0], atol=1e-9)
    with pytest.raises(ConfigError):
        sensor.add_segment(WrenchSegment(t_start_s=2.0, t_end_s=1.0))


def test_force_noise_statistics():
    clock = SimClock(threading.RLock(), 0.002)
    sensor = SimForceSensor(SimForceSensorConfig(noise_force_n=0.2, seed=1), clock)
    f = np.array([sensor.read().force_n for _ in range(2000)])
    assert f.std() == pytest.approx(0.2, rel=0.08) and abs(f.mean()) < 0.02


def _rig_cfg(overrides):
    sim_config.register(ConfigStore.instance())
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose(overrides=["+world=sim", "+robot=sim", "+camera=sim", "+force_sensor=sim", *overrides])


def test_open_rig_from_composed_config_and_closing_stops_the_robot():
    cfg = _rig_cfg(["force_sensor.bias_force_n=[0,0,1.5]"])
    with open_rig(cfg) as rig:
        assert rig.world is not None and rig.clock.now() == 0.0
        rig.place_target(255.0, 10.0, 0.0)
        np.testing.assert_allclose(rig.world.die_xy_mm(), [255.0, 10.0])
        rig.robot.move_pose([255.0, 0.0, 190.0, 0.0, 90.0, 0.0])
        rig.robot.wait_idle(10.0)
        assert rig.world.tcp_die_error_mm() == pytest.approx(10.0)
        assert rig.camera.read().image.shape == (480, 640, 3)
        assert rig.force_sensor.read().force_n[2] == pytest.approx(1.5)
        rig.robot.set_vel_timeout(1.0)
        rig.robot.move_joints_vel([10.0, 0, 0, 0, 0, 0])
        rig.clear_target()
        assert rig.world.die_xy_mm() is None
        robot = rig.robot
    assert robot.is_idle()


def test_open_rig_stops_on_exception_and_rejects_unknown_kinds():
    cfg = {"robot": {"kind": "sim"}, "camera": {"kind": "sim"}, "world": {}}
    with pytest.raises(RuntimeError), open_rig(cfg) as rig:
        rig.robot.set_vel_timeout(1.0)
        rig.robot.move_joints_vel([10.0, 0, 0, 0, 0, 0])
        robot = rig.robot
        raise RuntimeError("boom")
    assert robot.is_idle()
    with (
        pytest.raises(ConfigError, match=r"robot\.kind"),
        open_rig({"robot": {"kind": "ur5"}, "camera": {"kind": "sim"}}),
    ):
        pass
    with (
        pytest.raises(ConfigError, match="bogus"),
        open_rig({"robot": {"kind": "sim", "bogus": 1}, "camera": {"kind": "sim"}}),
    ):
        pass


def test_mistyped_key_fails_at_composition():
    with pytest.raises(ConfigCompositionException, match=r"^Could not override 'robot\.bogus'") as failed:
        _rig_cfg(["robot.bogus=1"])
    assert isinstance(failed.value.__cause__, ConfigAttributeError)
    assert str(failed.value.__cause__).startswith("Key 'bogus' not in 'SimRobotConfig'")


def test_background_clock_drives_robot_and_camera_from_other_threads():
    cfg = {"robot": {"kind": "sim"}, "camera": {"kind": "sim"}, "world": {}}
    with open_rig(cfg) as rig:
        rig.clock.start_background()
        wall0 = time.monotonic()
        rig.robot.set_vel_timeout(1.0)
        rig.robot.move_joints_vel([20.0, 0, 0, 0, 0, 0])
        frames = []
        reader = threading.Thread(target=lambda: frames.extend(rig.camera.read() for _ in range(5)))
        reader.start()
        reader.join(timeout=10.0)

        def lag_s() -> float:
            return abs(rig.clock.now() - (time.monotonic() - wall0))

        # a render holds the world's lock (on a loaded machine five held the clock back for most of a
        # second); then the clock catches up on the wall time it missed and keeps to it
        wait_until(lambda: lag_s() < 0.1, 2.0, "the simulated time to catch up with the wall time")
        holds_for(lambda: lag_s() < 0.1, 0.3, "the simulated time keeps to the wall time")
        q1 = rig.robot.joints_deg()[0]
        rig.clock.stop_background()
    assert q1 > 1.0  # ~20 deg/s for >= 0.3 s (minus the ramp)
    assert len(frames) == 5 and all(f.image.shape == (480, 640, 3) for f in frames)
