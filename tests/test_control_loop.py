"""The tick: DLS through the wrist singularity, EMA, switching, stale/NaN halts.

The loop is driven by a scripted straight-down twist instead of a CNN (so it
does not depend on training quality) and integrated kinematically
(q += qdot * dt), which is what a perfect velocity-mode robot does.
"""

import numpy as np
import pytest

from servonet.control import (
    ControlConfig,
    EmaFilter,
    NetworkSwitch,
    SafetyConfig,
    SafetyStatus,
    ServoController,
    SwitchingConfig,
    twist_to_joint_rates,
)
from servonet.devices import Frame
from servonet.kinematics import MECA500, inverse_kinematics, tcp_velocity

IMG = np.zeros((8, 8, 3), np.uint8)
START_HIGH = np.array([255.0, 0.0, 300.0, 0.0, 90.0, 0.0])
# straight down with the small lateral component a real network always has
DOWN = np.array([0.0, 0.05, -1.0, 0.0, 0.0, 0.0])


class Scripted:
    def __init__(self, v, role="coarse"):
        self.v = np.asarray(v, dtype=float)
        self.calls = 0

    def predict(self, image):
        self.calls += 1
        return self.v


def descend(cfg: ControlConfig, steps: int = 700):
    ctl = ServoController({"coarse": Scripted(DOWN)}, cfg)
    q = inverse_kinematics(START_HIGH, np.zeros(6))
    rows = []
    t = 0.0
    for k in range(steps):
        out = ctl.tick(q, Frame(IMG, t, k), None, t)
        rows.append(out.record)
        if out.arrived or out.ends_run:
            break
        q = q + out.qdot_deg_s * cfg.dt_s
        t += cfg.dt_s
    return rows, out


def test_dls_stays_bounded_through_q5_zero_while_plain_inverse_exceeds_limits():
    no_kappa_rule = SafetyConfig(kappa_decelerate=float("inf"), kappa_hard_stop=float("inf"))
    dls_rows, dls_out = descend(ControlConfig(dls=True, safety=no_kappa_rule))
    q5 = np.array([r["q5"] for r in dls_rows])
    assert q5[0] > 25.0 and q5.min() < -100.0  # crossed q5 = 0 on the way down (q5 = +29.8 at z = 300)
    assert dls_out.arrived and dls_rows[-1]["tcp_z_mm"] <= 17.0
    raw = max(r["speed_ratio_raw"] for r in dls_rows)
    assert raw < 0.3  # bounded: well inside the Table 3.1 limits before any saturation

    plain_rows, _ = descend(ControlConfig(dls=False, safety=no_kappa_rule), steps=400)
    raw_plain = max(r["speed_ratio_raw"] for r in plain_rows)
    assert raw_plain > 1.0  # the undamped inverse asks for more than the joints can do
    # the uniform speed scale caps what is sent, and the wrist spins (thesis Fig. 6.9)
    assert max(r["speed_ratio_cmd"] for r in plain_rows) <= 1.0 + 1e-9
    assert any(r["safety_status"] & SafetyStatus.SPEED_SCALED for r in plain_rows)
    assert max(abs(r["q4"]) for r in plain_rows) > 90.0
    assert max(abs(r["q4"]) for r in dls_rows) < 20.0


def test_default_supervisor_passes_dls_and_stops_plain_inverse_at_the_singularity():
    dls_rows, dls_out = descend(ControlConfig(dls=True))
    assert dls_out.arrived
    assert any(r["safety_status"] & SafetyStatus.SINGULARITY_DECEL for r in dls_rows)
    plain_rows, _ = descend(ControlConfig(dls=False), steps=300)
    assert any(r["safety_status"] & SafetyStatus.SINGULARITY_STOP for r in plain_rows)
    assert min(r["tcp_z_mm"] for r in plain_rows) > 240.0  # held above the q5 = 0 height (~252.5)


def test_dls_matches_damped_formula_in_scaled_units():
    cfg = ControlConfig()
    q = inverse_kinematics(np.array([255.0, 0.0, 190.0, 0.0, 90.0, 0.0]), np.zeros(6))
    twist = np.array([1.0, -2.0, -10.0, 0.5, 0.0, 1.0])
    qdot, jac_uc = twist_to_joint_rates(q, twist, cfg)
    # second method: SVD filter factors s / (s^2 + lambda^2) on the scaled Jacobian
    u, sv, vt = np.linalg.svd(jac_uc)
    twist_uc = np.concatenate([twist[:3] / cfg.length_scale_mm, np.deg2rad(twist[3:])])
    expected = vt.T @ (sv / (sv**2 + cfg.damping**2) * (u.T @ twist_uc))
    np.testing.assert_allclose(qdot, np.rad2deg(expected), rtol=1e-9, atol=1e-9)
    # away from singularities DLS is close to the exact inverse (s_min = 0.14 here: <= 5 % off)
    np.testing.assert_allclose(tcp_velocity(q, qdot), twist, rtol=0.06, atol=0.06)
    cfg_plain = ControlConfig(dls=False)
    qdot_plain, _ = twist_to_joint_rates(q, twist, cfg_plain)
    np.testing.assert_allclose(tcp_velocity(q, qdot_plain), twist, atol=1e-9)


def test_ema_alpha_half_step_response_and_reset():
    ema = EmaFilter(0.5, 2)
    out = [ema.update([1.0, -2.0]) for _ in range(5)]
    np.testing.assert_allclose([o[0] for o in out], [0.5, 0.75, 0.875, 0.9375, 0.96875])
    ema.reset()
    np.testing.assert_allclose(ema.update([1.0, 1.0]), [0.5, 0.5])


def test_saturation_happens_before_smoothing():
    # a twist far too fast for the joints: what is sent is within limits from tick 1
    cfg = ControlConfig()
    cfg.gains.coarse.linear_mm_s = 5000.0
    ctl = ServoController({"coarse": Scripted([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])}, cfg)
    q = inverse_kinematics(np.array([255.0, 0.0, 190.0, 0.0, 90.0, 0.0]), np.zeros(6))
    out = ctl.tick(q, Frame(IMG, 0.0, 0), None, 0.0)
    assert out.status & SafetyStatus.SPEED_SCALED
    ratio = np.max(np.abs(out.qdot_deg_s) / MECA500.joint_speed_limits_deg_s)
    assert ratio == pytest.approx(0.5)  # alpha * (saturated to exactly 1.0)


def test_switch_hysteresis():
    sw = NetworkSwitch(SwitchingConfig(refine_below_mm=40.0, hysteresis_mm=5.0))
    seq = [100, 41, 40, 39, 43, 44.9, 45.1, 44, 40]
    assert [sw.select(z) for z in seq] == [
        "coarse",
        "coarse",
        "refine",
        "refine",
        "refine",
        "refine",
        "coarse",
        "coarse",
        "refine",
    ]
    sw.reset()
    assert sw.select(30.0) == "refine"


def test_controller_uses_refine_below_h_and_gains_per_role():
    cfg = ControlConfig()
    coarse, refine = Scripted([0, 0, -1, 0, 0, 0]), Scripted([0, 0, -1, 0, 0, 0])
    ctl = ServoController({"coarse": coarse, "refine": refine}, cfg)
    for z, role, speed in [(60.0, "coarse", 15.0), (39.0, "refine", 5.0)]:
        q = inverse_kinematics(np.array([255.0, 0.0, z, 0.0, 90.0, 0.0]), np.zeros(6))
        out = ctl.tick(q, Frame(IMG, 0.0, 0), None, 0.0)
        assert out.record["network"] == role
        assert out.record["twist_vz_mm_s"] == pytest.approx(-speed)
    assert coarse.calls == 1 and refine.calls == 1


def test_stale_frame_halts_then_recovers():
    cfg = ControlConfig()
    ctl = ServoController({"coarse": Scripted(DOWN)}, cfg)
    q = inverse_kinematics(np.array([255.0, 0.0, 150.0, 0.0, 90.0, 0.0]), np.zeros(6))
    assert np.any(ctl.tick(q, Frame(IMG, 0.0, 0), None, 0.0).qdot_deg_s)
    stale = ctl.tick(q, Frame(IMG, 0.0, 0), None, 0.21)  # frame 0.21 s old > 4 dt
    assert stale.status == SafetyStatus.STALE_FRAME and not np.any(stale.qdot_deg_s) and not stale.ends_run
    fresh = ctl.tick(q, Frame(IMG, 0.25, 1), None, 0.25)
    # the EMA restarts from rest after a halt: half of the raw command
    assert fresh.status == SafetyStatus.OK
    assert np.max(np.abs(fresh.qdot_deg_s)) > 0
    missing = ctl.tick(q, None, None, 0.3)
    assert missing.status == SafetyStatus.STALE_FRAME


@pytest.mark.parametrize("where", ["network", "joints", "wrench"])
def test_nan_halts_and_ends(where):
    from servonet.devices import Wrench

    cfg = ControlConfig()
    v = DOWN.copy()
    if where == "network":
        v[2] = np.nan
    ctl = ServoController({"coarse": Scripted(v)}, cfg)
    q = inverse_kinematics(np.array([255.0, 0.0, 150.0, 0.0, 90.0, 0.0]), np.zeros(6))
    wrench = None
    if where == "joints":
        q = q.copy()
        q[3] = np.nan
    if where == "wrench":
        wrench = Wrench(np.array([np.nan, 0.0, 0.0]), np.zeros(3), 0.0)
    out = ctl.tick(q, Frame(IMG, 0.0, 0), wrench, 0.0)
    assert out.status & SafetyStatus.NONFINITE and out.ends_run
    assert not np.any(out.qdot_deg_s)


def test_arrival_stops_with_zero_velocity():
    ctl = ServoController({"coarse": Scripted(DOWN)}, ControlConfig())
    q = inverse_kinematics(np.array([240.0, 0.0, 16.9, 0.0, 90.0, 0.0]), np.zeros(6))
    out = ctl.tick(q, Frame(IMG, 0.0, 0), None, 0.0)
    assert out.arrived and not np.any(out.qdot_deg_s)


@pytest.mark.parametrize(("raw", "moves"), [([0.0, 0.1, -0.3, 0, 0, 0], False), ([0.0, 0.1, -0.6, 0, 0, 0], True)])
def test_presence_gate_holds_still_when_the_network_sees_no_target(raw, moves):
    """Blank frames are labelled 0: a small raw output means no die, so no motion."""
    cfg = ControlConfig(presence_threshold=0.5)
    ctl = ServoController({"coarse": Scripted(raw)}, cfg)
    q = inverse_kinematics(np.array([255.0, 0.0, 190.0, 0.0, 90.0, 0.0]), np.zeros(6))
    rec = ctl.tick(q, Frame(IMG, 0.0, 0), None, 0.0).record
    linear = np.linalg.norm([rec["twist_vx_mm_s"], rec["twist_vy_mm_s"], rec["twist_vz_mm_s"]])
    # Above the gate the direction is renormalized to the full coarse gain; below it, nothing.
    assert linear == pytest.approx(cfg.gains.coarse.linear_mm_s if moves else 0.0)


class Gated(Scripted):
    """A scripted predictor carrying its own measured gate (as an exported policy does)."""

    def __init__(self, v, presence_threshold):
        super().__init__(v)
        self.presence_threshold = presence_threshold


@pytest.mark.parametrize(
    ("own", "from_policy", "moves"),
    [(0.5, True, False), (0.5, False, True), (None, True, True), (0.2, True, True)],
)
def test_presence_gate_is_the_policys_own_where_it_has_one(own, from_policy, moves):
    """Raw norm 0.4: the policy's measured 0.5 holds still, the configured 0.25 (or its own 0.2) moves."""
    cfg = ControlConfig(presence_threshold=0.25, presence_from_policy=from_policy)
    ctl = ServoController({"coarse": Gated([0.0, 0.0, -0.4, 0, 0, 0], own)}, cfg)
    assert ctl.presence["coarse"] == (own if from_policy and own is not None else 0.25)
    q = inverse_kinematics(np.array([255.0, 0.0, 190.0, 0.0, 90.0, 0.0]), np.zeros(6))
    rec = ctl.tick(q, Frame(IMG, 0.0, 0), None, 0.0).record
    assert abs(rec["twist_vz_mm_s"]) == pytest.approx(cfg.gains.coarse.linear_mm_s if moves else 0.0)
