"""Scripted events during an episode: die moves (§6.3.1) and operator pushes (§6.3.4).

The ``events`` config group (``conf/events/*.yaml``) is typed by
:class:`EventsConfig`; evaluation scenarios build one per episode.
:class:`ScriptedEvents` plays it as an ``on_tick`` hook for ``run_episode``. Times are
relative to the loop's first tick. Die moves go through ``rig.place_target``
(sim: placed; hardware: the operator is prompted). Pushes are scheduled on
the simulated force sensor (``add_segment``) at the first tick; a push given
in the base frame is turned into the sensor frame with the EE orientation at
that tick (the servo keeps the orientation nearly constant).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from servonet.errors import ConfigError
from servonet.kinematics import MECA500, ArmModel, forward_kinematics

__all__ = ["DieMoveEvent", "EventsConfig", "PushEvent", "ScriptedEvents"]

_FRAMES = ("base", "sensor")


@dataclass
class DieMoveEvent:
    """The die is moved (sim: placed; hardware: the operator is asked) during the run.

    Attributes:
        t_s: time after the loop's first tick, s.
        die: new placement ``[x_mm, y_mm, yaw_deg]``.
    """

    t_s: float = 0.0
    die: list[float] = field(default_factory=lambda: [255.0, 0.0, 0.0])


@dataclass
class PushEvent:
    """An operator push, felt by the (simulated) force sensor.

    Attributes:
        t_start_s, t_end_s: window after the loop's first tick, s.
        force_n: (3,) force, N, in ``frame``.
        torque_nm: (3,) torque, N*m, in ``frame``.
        ramp_s: linear ramp in and out, s.
        frame: ``base`` (converted to the sensor frame with the EE orientation
            at the first tick and the admittance ``sensor_to_ee``) or ``sensor``.
    """

    t_start_s: float = 0.0
    t_end_s: float = 0.0
    force_n: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    torque_nm: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    ramp_s: float = 0.1
    frame: str = "base"


@dataclass
class EventsConfig:
    """Scripted events of a run (``conf/events/*.yaml``, thesis §6.3.1 and §6.3.4)."""

    name: str = "none"
    die_moves: list[DieMoveEvent] = field(default_factory=list)
    pushes: list[PushEvent] = field(default_factory=list)


class ScriptedEvents:
    """``on_tick(t_s, rig, record)`` hook playing an :class:`EventsConfig`.

    Args:
        cfg: the events.
        sensor_to_ee: (3, 3) sensor -> EE rotation (``control.admittance.sensor_to_ee``).
        arm: the arm model (EE orientation from the measured joints).
    """

    def __init__(self, cfg: EventsConfig, sensor_to_ee: Any, arm: ArmModel = MECA500):
        for p in cfg.pushes:
            if p.frame not in _FRAMES:
                raise ConfigError(f"events.pushes[].frame={p.frame!r}: use one of {_FRAMES}")
        self.cfg = cfg
        self.sensor_to_ee = np.asarray(sensor_to_ee, dtype=float)
        self.arm = arm
        self._t0: float | None = None
        self._pending = sorted(cfg.die_moves, key=lambda e: e.t_s)
        self.log: list[dict] = []

    def _schedule_pushes(self, t0: float, rig: Any, q_deg: np.ndarray) -> None:
        if not self.cfg.pushes:
            return
        sensor = rig.force_sensor
        if sensor is None or not hasattr(sensor, "add_segment"):
            raise ConfigError(
                f"events '{self.cfg.name}' has pushes but the force sensor ({type(sensor).__name__}) cannot be "
                "scripted; use force_sensor=sim (on hardware, push the arm by hand)"
            )
        from servonet.sim import WrenchSegment

        base_to_sensor = (forward_kinematics(q_deg, self.arm)[:3, :3] @ self.sensor_to_ee).T
        for p in self.cfg.pushes:
            f, tau = np.asarray(p.force_n, float), np.asarray(p.torque_nm, float)
            if p.frame == "base":
                f, tau = base_to_sensor @ f, base_to_sensor @ tau
            sensor.add_segment(
                WrenchSegment(
                    t_start_s=t0 + p.t_start_s,
                    t_end_s=t0 + p.t_end_s,
                    force_n=f.tolist(),
                    torque_nm=tau.tolist(),
                    ramp_s=p.ramp_s,
                )
            )
            self.log.append({"t_s": t0 + p.t_start_s, "event": "push", "force_sensor_n": f.tolist()})

    def __call__(self, t_s: float, rig: Any, record: dict) -> None:
        """Fires the events due at ``t_s`` (rig clock, s); marks ``record["event"]``."""
        if self._t0 is None:
            self._t0 = t_s
            q = np.array([record[f"q{i}"] for i in range(1, 7)])
            self._schedule_pushes(t_s, rig, q)
        fired = []
        while self._pending and t_s - self._t0 >= self._pending[0].t_s - 1e-9:
            move = self._pending.pop(0)
            rig.place_target(*[float(v) for v in move.die])
            fired.append(f"die->{[float(v) for v in move.die]}")
            self.log.append({"t_s": t_s, "event": "die_move", "die": [float(v) for v in move.die]})
        record["event"] = ";".join(fired)
