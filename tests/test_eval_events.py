"""Scripted events: die moves at their times, pushes scheduled in the sensor frame."""

import numpy as np
import pytest

from servonet.control import ControlConfig
from servonet.errors import ConfigError
from servonet.evaluation.events import DieMoveEvent, EventsConfig, PushEvent, ScriptedEvents
from servonet.kinematics import forward_kinematics, inverse_kinematics

Q = inverse_kinematics(np.array([255.0, 0.0, 150.0, 0.0, 90.0, 0.0]), np.zeros(6))
R_S2E = np.asarray(ControlConfig().admittance.sensor_to_ee)


class FakeSensor:
    def __init__(self):
        self.segments = []

    def add_segment(self, seg):
        self.segments.append(seg)


class FakeRig:
    def __init__(self):
        self.placed: list[tuple[float, float, float]] = []
        self.force_sensor: FakeSensor | None = FakeSensor()

    def place_target(self, x, y, yaw):
        self.placed.append((x, y, yaw))


def record():
    return {f"q{i + 1}": float(v) for i, v in enumerate(Q)}


def test_die_moves_fire_once_at_their_time_after_the_first_tick():
    cfg = EventsConfig(
        name="t", die_moves=[DieMoveEvent(0.3, [240.0, 5.0, 10.0]), DieMoveEvent(0.1, [220.0, 0.0, 0.0])]
    )
    ev, rig = ScriptedEvents(cfg, R_S2E), FakeRig()
    fired = []
    for k in range(10):
        rec = record()
        ev(100.0 + 0.05 * k, rig, rec)
        fired.append(rec["event"])
    assert rig.placed == [(220.0, 0.0, 0.0), (240.0, 5.0, 10.0)]
    assert [i for i, e in enumerate(fired) if e] == [2, 6]


def test_base_frame_push_becomes_the_sensor_force_the_admittance_maps_back():
    cfg = EventsConfig(name="p", pushes=[PushEvent(1.0, 2.0, [0.0, 3.0, 0.0], [0.0, 0.0, 0.0], 0.1, "base")])
    ev, rig = ScriptedEvents(cfg, R_S2E), FakeRig()
    ev(10.0, rig, record())
    assert rig.force_sensor is not None
    (seg,) = rig.force_sensor.segments
    assert (seg.t_start_s, seg.t_end_s) == (11.0, 12.0)
    back = forward_kinematics(Q)[:3, :3] @ R_S2E @ np.asarray(seg.force_n)
    np.testing.assert_allclose(back, [0.0, 3.0, 0.0], atol=1e-9)


def test_pushes_need_a_scriptable_sensor_and_a_known_frame():
    rig = FakeRig()
    rig.force_sensor = None
    ev = ScriptedEvents(EventsConfig(pushes=[PushEvent(0.0, 1.0, [1.0, 0, 0])]), R_S2E)
    with pytest.raises(ConfigError, match="force_sensor=sim"):
        ev(0.0, rig, record())
    with pytest.raises(ConfigError, match="frame"):
        ScriptedEvents(EventsConfig(pushes=[PushEvent(frame="tool")]), R_S2E)


@pytest.mark.parametrize("name", ["none", "moving_die", "push"])
def test_event_files_compose(name):
    from conftest import compose_app

    cfg = compose_app("servo", ["policy.coarse=x", f"events={name}"])
    assert cfg.events.name == name
