"""The rig's hardware branches (robot=meca500, camera=usb, force_sensor=bota).

Against the protocol twin, its MJPEG endoscope and the Bota dummy interface.
"""

from __future__ import annotations

import builtins

import imageio.v3 as iio
import numpy as np
import pytest

from conftest import compose_app
from polling import wait_until
from servonet.devices import WallClock
from servonet.hardware import BotaForceSensor, Meca500Robot, UsbCamera
from servonet.rig import open_rig

pytestmark = [pytest.mark.slow, pytest.mark.timeout(60)]  # every test here uses a heavy fixture


@pytest.mark.parametrize("confirm", [False, True])
def test_hardware_rig_against_the_twin(start_twin, tmp_path, monkeypatch, confirm):
    twin = start_twin("mjpeg_port=0")
    cfg = compose_app(
        "servo",
        [
            "robot=meca500",
            f"robot.address={twin.address}",
            "robot.handle_sigint=false",
            "robot.vel_timeout_s=1.0",
            f"robot.confirm_target_placement={str(confirm).lower()}",
            f"robot.target_snapshot_dir={tmp_path}",
            "camera=usb",
            f"camera.source={twin.stream_url}",
            "force_sensor=bota",
        ],
    )
    asked = []
    monkeypatch.setattr(builtins, "input", lambda text="": asked.append(text) or "")
    with open_rig(cfg) as rig:
        assert isinstance(rig.robot, Meca500Robot) and isinstance(rig.camera, UsbCamera)
        assert isinstance(rig.force_sensor, BotaForceSensor) and isinstance(rig.clock, WallClock)
        assert rig.world is None
        assert twin.server.arm.activated and twin.server.arm.homed  # the rig activated it
        assert twin.rig.robot.vel_timeout_s == pytest.approx(1.0)
        rig.place_target(255.0, 5.0, 0.0)
        saved = sorted(tmp_path.glob("live_view_*.png"))
        assert len(saved) == 1 and iio.imread(saved[0]).shape == (480, 640, 3)
        assert len(asked) == (1 if confirm else 0)
        if confirm:
            assert "x=255.0 mm, y=5.0 mm" in asked[0] and str(saved[0]) in asked[0]
        np.testing.assert_allclose(rig.force_sensor.read().force_n, 0.0, atol=0.5)  # tared at start
        rig.robot.move_joints_vel(np.array([20.0, 0, 0, 0, 0, 0]))
        wait_until(lambda: twin.rig.robot.joint_vel_deg_s()[0] == pytest.approx(20.0), 0.9, "J1 at 20 deg/s")
    # leaving the rig stops the arm long before the 1 s velocity timeout
    wait_until(lambda: not np.any(twin.rig.robot.joint_vel_deg_s()), 0.5, "the arm stopped by the rig's exit")
    wait_until(lambda: not twin.server.control_connected, 1.0, "the control connection closed")
