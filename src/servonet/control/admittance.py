"""Admittance-like branch (thesis ch. 5): a force drives a mass-damper velocity.

Per tick: the sensor wrench is rotated by the fixed sensor->EE rotation R and
then by the current EE orientation into the base frame (the twist the Jacobian
takes); each component at or below its gate (f_eps, tau_eps) is zeroed; the
backward-Euler update ``(D + M/dt) v_k = F_k + (M/dt) v_{k-1}`` runs in SI
(m/s, rad/s); a deadband v_eps and a clip follow; the result is converted to
mm/s and deg/s once, in :meth:`AdmittanceBranch.update`. Torques are rotated,
not transported: the moment arm from the sensor to the TCP is not added.

Engagement: while ``||f_bar|| > f_S`` (or ``||tau_bar|| > tau_S`` when set).
After the force drops the branch stays in charge until its velocity has
decayed into the deadband, then hands back to the CNN (the loop ramps the CNN
twist in from the last command, so the command does not jump).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from servonet.control.config import AdmittanceConfig
from servonet.twist import clip_twist

__all__ = ["AdmittanceOutput", "AdmittanceBranch", "wrench_to_base", "gate"]

_MM_PER_M = 1000.0


def wrench_to_base(wrench_sensor: np.ndarray, sensor_to_ee: np.ndarray, ee_to_base: np.ndarray) -> np.ndarray:
    """Rotates a sensor-frame wrench into the base frame.

    Args:
        wrench_sensor: (6,) ``[f (N), tau (N*m)]`` in the sensor frame.
        sensor_to_ee: (3, 3) rotation sensor -> EE (thesis R).
        ee_to_base: (3, 3) current EE orientation in the base frame.

    Returns:
        (6,) wrench in the base frame, N and N*m.
    """
    rot = ee_to_base @ sensor_to_ee
    w = np.asarray(wrench_sensor, dtype=float)
    return np.concatenate([rot @ w[:3], rot @ w[3:]])


def gate(values: np.ndarray, threshold: float) -> np.ndarray:
    """Zeroes each component whose magnitude is at or below ``threshold``."""
    return np.where(np.abs(values) > threshold, values, 0.0)


@dataclass(frozen=True)
class AdmittanceOutput:
    """One tick of the admittance branch.

    Attributes:
        engaged: whether the branch commands the arm this tick.
        twist: (6,) ``[mm/s, deg/s]`` base-frame twist (zeros when not engaged).
        wrench_base: (6,) gated wrench in the base frame, N and N*m.
        force_norm_n: ``||f_bar||``, N.
    """

    engaged: bool
    twist: np.ndarray
    wrench_base: np.ndarray
    force_norm_n: float


class AdmittanceBranch:
    """Mass-damper admittance with switching and hand-back.

    Args:
        cfg: parameters (SI inside, see :class:`AdmittanceConfig`).
        dt_s: loop period, s.
    """

    def __init__(self, cfg: AdmittanceConfig, dt_s: float):
        mass = np.asarray(cfg.mass, dtype=float)  # ranges checked by AdmittanceConfig
        damping = np.asarray(cfg.damping, dtype=float)
        rot = np.asarray(cfg.sensor_to_ee, dtype=float)
        self.cfg = cfg
        self.dt_s = dt_s
        self._m_dt = mass / dt_s
        self._lhs = damping + self._m_dt  # diagonal (D + M/dt)
        self._sensor_to_ee = rot
        self._v_si = np.zeros(6)
        self.engaged = False

    def reset(self) -> None:
        """Back to rest, not engaged."""
        self._v_si = np.zeros(6)
        self.engaged = False

    @staticmethod
    def _to_si(twist: np.ndarray) -> np.ndarray:
        t = np.asarray(twist, dtype=float)
        return np.concatenate([t[:3] / _MM_PER_M, np.deg2rad(t[3:])])

    @staticmethod
    def _from_si(v_si: np.ndarray) -> np.ndarray:
        return np.concatenate([v_si[:3] * _MM_PER_M, np.rad2deg(v_si[3:])])

    def update(self, wrench_sensor: np.ndarray, ee_to_base: np.ndarray, current_twist: np.ndarray) -> AdmittanceOutput:
        """One tick.

        Args:
            wrench_sensor: (6,) sensor-frame wrench, N and N*m.
            ee_to_base: (3, 3) current EE orientation in the base frame.
            current_twist: (6,) twist commanded last tick, mm/s and deg/s; the
                integrator starts from it on engagement (bumpless transfer).

        Returns:
            The branch's decision and twist.
        """
        cfg = self.cfg
        w = wrench_to_base(wrench_sensor, self._sensor_to_ee, ee_to_base)
        f_bar = gate(w[:3], cfg.force_eps_n)
        tau_bar = gate(w[3:], cfg.torque_eps_nm)
        f_norm = float(np.linalg.norm(f_bar))
        pushed = f_norm > cfg.switch_force_n or (
            cfg.switch_torque_nm is not None and float(np.linalg.norm(tau_bar)) > cfg.switch_torque_nm
        )
        w_bar = np.concatenate([f_bar, tau_bar])
        if not cfg.enabled or (not pushed and not self.engaged):
            self._v_si = np.zeros(6)
            return AdmittanceOutput(False, np.zeros(6), w_bar, f_norm)
        if not self.engaged:
            self._v_si = self._to_si(current_twist)
            self.engaged = True
        v = gate((w_bar + self._m_dt * self._v_si) / self._lhs, cfg.velocity_deadband)
        if not pushed and not np.any(v):
            self.reset()  # decayed into the deadband: hand back to the CNN
            return AdmittanceOutput(False, np.zeros(6), w_bar, f_norm)
        twist = self._from_si(v)
        twist = clip_twist(twist, cfg.max_linear_mm_s, cfg.max_angular_deg_s)
        self._v_si = self._to_si(twist)  # the clipped velocity is the integrator's memory (no wind-up)
        return AdmittanceOutput(True, twist, w_bar, f_norm)
