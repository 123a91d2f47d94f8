"""Admittance branch (thesis ch. 5): step response, frames, gates, switching, hand-back."""

import numpy as np
import pytest

from servonet.control import AdmittanceBranch, AdmittanceConfig, ControlConfig, ServoController, gate, wrench_to_base
from servonet.devices import TCP_ANGULAR_SPEED_LIMIT_DEG_S, TCP_SPEED_LIMIT_MM_S, Frame, Wrench
from servonet.kinematics import euler_xyz_to_matrix, forward_kinematics, inverse_kinematics

R_THESIS = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
EE_WORK = euler_xyz_to_matrix([0.0, 90.0, 0.0])  # working orientation [0, 90, 0]
DT = 0.05


def sensor_force_for_base(force_base: np.ndarray, ee_to_base: np.ndarray = EE_WORK) -> np.ndarray:
    """The sensor-frame force that maps to ``force_base`` (inverse of both rotations)."""
    return (ee_to_base @ R_THESIS).T @ force_base


def test_wrench_rotation_uses_thesis_r_then_ee_orientation():
    w = np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3])
    ee = euler_xyz_to_matrix([10.0, 80.0, -30.0])
    out = wrench_to_base(w, R_THESIS, ee)
    np.testing.assert_allclose(out[:3], ee @ (R_THESIS @ w[:3]))
    np.testing.assert_allclose(out[3:], ee @ (R_THESIS @ w[3:]))
    # sensor x -> EE -z (R's first column) -> base: at [0,90,0] EE z is base +x, so base -x
    np.testing.assert_allclose(
        wrench_to_base(np.array([1.0, 0, 0, 0, 0, 0]), R_THESIS, EE_WORK)[:3], [-1.0, 0, 0], atol=1e-12
    )


def test_per_axis_gate():
    np.testing.assert_array_equal(gate(np.array([0.5, -0.51, 0.2, -3.0]), 0.5), [0.0, -0.51, 0.0, -3.0])


@pytest.mark.parametrize("force_n, damping", [(2.0, 100.0), (5.0, 100.0), (3.0, 40.0)])
def test_step_response_settles_at_f_over_d(force_n, damping):
    cfg = AdmittanceConfig(
        damping=[damping] * 6, max_linear_mm_s=TCP_SPEED_LIMIT_MM_S
    )  # the arm's own limit: no clip at F/D
    adm = AdmittanceBranch(cfg, DT)
    f_base = np.array([0.0, force_n, 0.0])
    w = np.concatenate([sensor_force_for_base(f_base), np.zeros(3)])
    vy = []
    for _ in range(200):
        out = adm.update(w, EE_WORK, np.zeros(6))
        assert out.engaged
        vy.append(out.twist[1])
    v_ss_mm_s = force_n / damping * 1000.0  # SI F/D (m/s) converted once to mm/s
    assert vy[-1] == pytest.approx(v_ss_mm_s, rel=0.01)
    # backward Euler: first step v1 = F / (D + M/dt), monotone rise
    assert vy[0] == pytest.approx(force_n / (damping + 1.0 / DT) * 1000.0, rel=1e-9)
    assert np.all(np.diff(vy) >= -1e-12)
    np.testing.assert_allclose(out.twist[[0, 2, 3, 4, 5]], 0.0, atol=1e-9)


def test_torque_maps_to_deg_per_s_and_tau_switch_is_optional():
    w = np.array([0.0, 0.0, 0.0, 0.0, 2.0, 0.0])  # 2 N*m about sensor y = EE y
    off = AdmittanceBranch(AdmittanceConfig(), DT).update(w, EE_WORK, np.zeros(6))
    assert not off.engaged  # thesis: torque alone does not switch
    cfg = AdmittanceConfig(switch_torque_nm=1.0, max_angular_deg_s=TCP_ANGULAR_SPEED_LIMIT_DEG_S)
    adm = AdmittanceBranch(cfg, DT)
    for _ in range(200):
        out = adm.update(w, EE_WORK, np.zeros(6))
    assert out.engaged
    omega_base = EE_WORK @ R_THESIS @ np.array([0.0, 2.0, 0.0]) / 100.0  # rad/s
    np.testing.assert_allclose(out.twist[3:], np.rad2deg(omega_base), rtol=0.01, atol=1e-6)


def test_threshold_deadband_and_clip():
    cfg = AdmittanceConfig(max_linear_mm_s=5.0)
    adm = AdmittanceBranch(cfg, DT)
    small = np.concatenate([sensor_force_for_base(np.array([0.6, 0.6, 0.0])), np.zeros(3)])
    # each axis > f_eps but ||f|| = 0.85 N < f_S = 1 N: not engaged
    assert not adm.update(small, EE_WORK, np.zeros(6)).engaged
    big = np.concatenate([sensor_force_for_base(np.array([10.0, 0.0, 0.0])), np.zeros(3)])
    for _ in range(50):
        out = adm.update(big, EE_WORK, np.zeros(6))
    assert np.linalg.norm(out.twist[:3]) == pytest.approx(5.0)  # clipped (F/D would be 100 mm/s)


def test_release_decays_into_deadband_then_hands_back():
    adm = AdmittanceBranch(AdmittanceConfig(), DT)
    push = np.concatenate([sensor_force_for_base(np.array([0.0, 3.0, 0.0])), np.zeros(3)])
    for _ in range(40):
        out = adm.update(push, EE_WORK, np.zeros(6))
    assert out.engaged
    engaged_after_release = 0
    while adm.update(np.zeros(6), EE_WORK, np.zeros(6)).engaged:
        engaged_after_release += 1
        assert engaged_after_release < 20
    # v decays by (M/dt)/(D+M/dt) = 1/6 per tick from 30 mm/s: 3 ticks to reach 1e-4 m/s
    assert engaged_after_release == int(np.ceil(np.log(1e-4 / 0.03) / np.log(1 / 6))) - 1
    assert not adm.engaged


class Scripted:
    def __init__(self, v):
        self.v = np.asarray(v, dtype=float)

    def predict(self, image):
        return self.v


def _push_run(cfg: ControlConfig):
    ctl = ServoController({"coarse": Scripted([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])}, cfg)
    q = inverse_kinematics(np.array([255.0, 0.0, 150.0, 0.0, 90.0, 0.0]), np.zeros(6))
    img = np.zeros((8, 8, 3), np.uint8)
    branches, twists = [], []
    t = 0.0
    for k in range(120):
        f = np.array([0.0, 4.0, 0.0]) if 30 <= k < 60 else np.zeros(3)
        ee = forward_kinematics(q)[:3, :3]
        wrench = Wrench(sensor_force_for_base(f, ee), np.zeros(3), t)
        out = ctl.tick(q, Frame(img, t, k), wrench, t)
        branches.append(out.record["branch"])
        twists.append(ctl.last_twist.copy())
        q = q + out.qdot_deg_s * DT
        t += DT
    return ctl, branches, np.array(twists)


def test_controller_switches_to_admittance_and_back_without_a_jump():
    ctl, branches, twists = _push_run(ControlConfig())
    assert branches[:30] == ["cnn"] * 30
    assert all(b == "admittance" for b in branches[30:60])
    back = branches.index("cnn", 60)
    assert back <= 64
    # during the push the arm yields along +y (base) at F/D = 40 mm/s, clipped to 30 mm/s
    assert twists[55, 1] == pytest.approx(30.0, rel=0.05)
    # the CNN cruise (15 mm/s down) comes back by a ramp: per-tick change <= 15 / ramp steps
    steps = np.abs(np.diff(twists[back - 1 : back + 15, 2]))
    assert steps.max() <= 15.0 / ctl._ramp_steps + 1e-6
    assert twists[-1, 2] == pytest.approx(-15.0, rel=0.02)
    # without the ramp the first CNN tick jumps by alpha * 15 = 7.5 mm/s
    cfg = ControlConfig()
    cfg.admittance.handback_ramp_s = 0.0
    _, branches0, twists0 = _push_run(cfg)
    back0 = branches0.index("cnn", 60)
    assert np.abs(np.diff(twists0[back0 - 1 : back0 + 15, 2])).max() == pytest.approx(7.5, rel=0.05)


def _pushed_in_refine(cfg: ControlConfig, start_z_mm: float, ticks: int = 160):
    """Both networks straight down at 15 / 5 mm/s; a 4 N push along base y on ticks 10-39."""
    down = Scripted([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])
    ctl = ServoController({"coarse": down, "refine": down}, cfg)
    q = inverse_kinematics(np.array([255.0, 0.0, start_z_mm, 0.0, 90.0, 0.0]), np.zeros(6))
    img = np.zeros((8, 8, 3), np.uint8)
    rows, t = [], 0.0
    for k in range(ticks):
        f = np.array([0.0, 4.0, 0.0]) if 10 <= k < 40 else np.zeros(3)
        wrench = Wrench(sensor_force_for_base(f, forward_kinematics(q)[:3, :3]), np.zeros(3), t)
        out = ctl.tick(q, Frame(img, t, k), wrench, t)
        rows.append((out.record["branch"], out.record["network"], forward_kinematics(q)[2, 3], *ctl.last_twist[:3]))
        q = q + out.qdot_deg_s * DT
        t += DT
    return rows


def test_a_push_that_ends_in_the_refine_range_rises_into_the_coarse_view_first():
    cfg = ControlConfig()
    cfg.switching.rise_after_push_to_mm = 60.0
    rows = _pushed_in_refine(cfg, start_z_mm=38.0)
    branches = [r[0] for r in rows]
    assert branches[:10] == ["cnn"] * 10 and rows[5][1] == "refine"
    back = next(i for i in range(40, len(rows)) if branches[i] != "admittance")
    end = branches.index("cnn", back)
    assert set(branches[back:end]) == {"rise"} and end - back > 10
    assert rows[end - 1][2] < 60.0 <= rows[end][2]  # it rose to 60 mm, then
    assert rows[end][1] == "coarse"  # the coarse net drives from there (above h + hysteresis)
    ramp_and_ema = 10  # the hand-back ramp (5 ticks) and the EMA settle inside 10 ticks
    assert np.allclose(np.array(rows[back + ramp_and_ema : end])[:, 3:].astype(float), [0.0, 0.0, 30.0], atol=0.6)
    later = [r for r in rows[end:] if r[0] == "cnn" and r[2] < 40.0]
    assert later and later[0][1] == "refine"  # and down again into the refine range
    # without the setting the refine net resumes where the push left the arm
    plain = _pushed_in_refine(ControlConfig(), start_z_mm=38.0, ticks=60)
    back0 = next(i for i in range(40, 60) if plain[i][0] != "admittance")
    assert "rise" not in [r[0] for r in plain] and plain[back0][1] == "refine"
    # a push that ends above h: no rise
    high = _pushed_in_refine(cfg, start_z_mm=120.0, ticks=60)
    assert "rise" not in [r[0] for r in high]


def test_the_rise_must_end_above_the_coarse_hysteresis():
    from servonet.control.switching import SwitchingConfig
    from servonet.errors import ConfigError

    with pytest.raises(ConfigError, match="rise_after_push_to_mm"):
        SwitchingConfig(refine_below_mm=40.0, hysteresis_mm=5.0, rise_after_push_to_mm=45.0)
    with pytest.raises(ConfigError, match="rise_speed_mm_s"):
        SwitchingConfig(rise_after_push_to_mm=60.0, rise_speed_mm_s=0.0)
    assert SwitchingConfig(rise_after_push_to_mm=45.1).rise_after_push_to_mm == 45.1
