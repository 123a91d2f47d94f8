"""The Bota adapter against bota-driver's own ``Bota_Dummy`` interface (no sensor needed).

The dummy streams noise (std ~0.1 N) around a fixed offset of about [1, 2, 3] N and
[0.1, 0.2, 0.3] N*m, which taring must remove.
"""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from polling import wait_until
from servonet.errors import HardwareError
from servonet.hardware import BotaConfig, BotaForceSensor
from servonet.hardware.bota import resolve_config_file

pytestmark = pytest.mark.timeout(60)

DUMMY_OFFSET = np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3])  # what the dummy's software tare reports


def _mean_wrench(sensor: BotaForceSensor, n: int = 40) -> np.ndarray:
    """Mean of ``n`` successive frames, each newer than the last (fresh frames, not one cached reading)."""
    values, last_t_s = [], -np.inf

    def newer():
        w = sensor.read()
        return w if w.t_s > last_t_s else None

    for _ in range(n):
        w = wait_until(newer, 1.0, "a Bota frame newer than the last")
        values.append(w.as_vector())
        last_t_s = w.t_s
    return np.mean(values, axis=0)


@pytest.mark.slow  # bota-driver's software tare takes ~1.5 s
def test_untared_then_tared_dummy():
    with BotaForceSensor(BotaConfig(tare_on_start=False)) as sensor:
        raw = _mean_wrench(sensor)
        np.testing.assert_allclose(raw, DUMMY_OFFSET, atol=0.08)
        sensor.tare()
        tared = _mean_wrench(sensor)
        np.testing.assert_allclose(tared, 0.0, atol=0.08)
    sensor.close()  # idempotent


@pytest.mark.slow  # bota-driver's software tare takes ~1.5 s
def test_tare_at_start_and_frame_status_checked():
    sensor = BotaForceSensor(BotaConfig())  # tare_on_start: true
    try:
        tared = _mean_wrench(sensor, 30)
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
