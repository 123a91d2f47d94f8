"""The Bota adapter against bota-driver's own ``Bota_Dummy`` interface (no sensor needed):
the dummy streams noise (std ~0.1 N) around a fixed offset of about [1, 2, 3] N and
[0.1, 0.2, 0.3] N*m, which taring must remove."""

from __future__ import annotations

import json
import time
from types import SimpleNamespace

import numpy as np
import pytest

from servonet.errors import HardwareError
from servonet.hardware import BotaConfig, BotaForceSensor
from servonet.hardware.bota import resolve_config_file

pytestmark = pytest.mark.timeout(60)

DUMMY_OFFSET = np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3])  # what the dummy's software tare reports


def _mean_wrench(sensor: BotaForceSensor, n: int = 40) -> tuple[np.ndarray, list[float]]:
    values, times = [], []
    for _ in range(n):
        w = sensor.read()
        values.append(w.as_vector())
        times.append(w.t_s)
        time.sleep(0.012)  # > poll_period_s (5 ms): every read sees a newer frame
    return np.mean(values, axis=0), times


def test_untared_then_tared_dummy():
    with BotaForceSensor(BotaConfig(tare_on_start=False)) as sensor:
        raw, times = _mean_wrench(sensor)
        np.testing.assert_allclose(raw, DUMMY_OFFSET, atol=0.08)
        assert np.all(np.diff(times) > 0)  # fresh frames, not one cached reading
        sensor.tare()
        tared, _ = _mean_wrench(sensor)
        np.testing.assert_allclose(tared, 0.0, atol=0.08)
    sensor.close()  # idempotent


def test_tare_at_start_and_frame_status_checked():
    sensor = BotaForceSensor(BotaConfig())  # tare_on_start: true
    try:
        tared, _ = _mean_wrench(sensor, 30)
        np.testing.assert_allclose(tared, 0.0, atol=0.1)
        # fault injection: a frame flagged over range must not read as a force
        flagged = SimpleNamespace(
            force=[0.0, 0.0, 0.0], torque=[0.0, 0.0, 0.0], status=SimpleNamespace(invalid=0, overrange=1, throttled=0)
        )
        sensor._stop.set()  # park the reader so the injected frame stays the newest
        sensor._thread.join(timeout=5)
        sensor._publish(flagged)
        with pytest.raises(HardwareError, match="overrange"):
            sensor.read()
    finally:
        sensor.close()


def test_config_errors(tmp_path):
    with pytest.raises(HardwareError, match="no such file"):
        BotaForceSensor(BotaConfig(config_file=str(tmp_path / "absent.json")))
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"not_driver_config": {}}))
    with pytest.raises(HardwareError, match="rejected"):
        BotaForceSensor(BotaConfig(config_file=str(bad)))
    assert resolve_config_file("force_sensor/bota_dummy.json").is_file()  # relative: under conf/
