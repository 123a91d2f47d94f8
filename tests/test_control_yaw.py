"""The loop servoes yaw (issue 12): only about base z, only for policies trained with rotation; the yaw error."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from servonet.control import ControlConfig, ServoController, run_episode
from servonet.control.summary import arrival_outcome, final_yaw_error_deg
from servonet.devices import Frame
from servonet.errors import ConfigError, PolicyError
from servonet.heads import DIRECTION, OFFSET, HeadSpec
from servonet.kinematics import euler_xyz_to_matrix, fold_yaw_deg, inverse_kinematics, yaw_deg, yawed_pose
from servonet.rig import open_rig

SIM = {"robot": {"kind": "sim"}, "camera": {"kind": "sim"}, "world": {}, "force_sensor": {"kind": "none"}}
BASE = [255.0, 0.0, 190.0, 0.0, 90.0, 0.0]
IMG = np.zeros((8, 8, 3), np.uint8)
_REF = euler_xyz_to_matrix([0.0, 90.0, 0.0])


def _tool_yaw(pose) -> float:
    return yaw_deg(euler_xyz_to_matrix(np.asarray(pose, float)[3:]), _REF)


class Scripted:
    def __init__(self, v, head: HeadSpec):
        self.v, self.head = np.asarray(v, dtype=float), head

    def predict(self, image):
        return self.v


class YawOracle:
    """The true remaining offset (offset head) or its direction (direction head) from the sim, yaw included.

    The x and y rotations it reports are noise the loop must ignore.
    """

    def __init__(self, rig, die, z_a_mm: float, head: HeadSpec):
        self.rig, self.die, self.z_a, self.head = rig, die, z_a_mm, head

    def predict(self, image):
        pose = np.asarray(self.rig.robot.pose(), dtype=float)
        lin = np.array([self.die[0], self.die[1], self.z_a]) - pose[:3]
        yaw_left = float(fold_yaw_deg(self.die[2] - _tool_yaw(pose)))
        if self.head.kind == DIRECTION:
            lin = lin / np.linalg.norm(lin)
        return np.r_[lin, 0.4, -0.3, yaw_left]


# ---------------------------------------------------------------- heads and settings
def test_the_head_records_whether_its_data_turned():
    assert HeadSpec.from_policy_meta({}, "p.json") == HeadSpec()  # before issue 12: no rotation
    assert HeadSpec.from_policy_meta({"head": {"kind": "direction", "yaw": True}}, "p.json").yaw
    entry = {"kind": "offset", "offset_scale_mm": 25.0, "offset_scale_deg": 10.0, "arrival_z_mm": 17.0, "yaw": True}
    assert HeadSpec.from_policy_meta({"head": entry}, "p.json") == HeadSpec(OFFSET, 25.0, 10.0, 17.0, True)
    assert not HeadSpec.from_policy_meta({"head": {**entry, "yaw": False}}, "p.json").yaw
    with pytest.raises(PolicyError, match=r"p\.json.*yaw"):
        HeadSpec.from_policy_meta({"head": {**entry, "yaw": "yes"}}, "p.json")
    assert HeadSpec().exported(None, Path("."), yaw=True).yaw
    with pytest.raises(ConfigError, match="success_yaw_threshold_deg"):
        ControlConfig(success_yaw_threshold_deg=0.0)
    assert ControlConfig().success_yaw_threshold_deg is None  # position only unless asked


def test_yaw_error_is_against_the_die_faces_modulo_90():
    for tool, die, err in [
        (0.0, 0.0, 0.0),
        (10.0, 100.0, 0.0),
        (30.0, 0.0, 30.0),
        (50.0, 0.0, 40.0),
        (-44.0, 46.0, 0.0),
    ]:
        euler = yawed_pose(np.r_[0.0, 0.0, 0.0, 0.0, 90.0, 0.0], tool)[3:]
        assert final_yaw_error_deg(euler, die) == pytest.approx(err, abs=1e-9)
    assert np.isnan(final_yaw_error_deg(np.array([np.nan, 90.0, 0.0]), 0.0))
    assert arrival_outcome(0.3, True, 1.0, 0.5, None) == "reached"
    assert arrival_outcome(0.3, True, 1.0, 1.5, 1.0) == "arrived_off_target"
    assert arrival_outcome(0.3, True, 1.0, 0.9, 1.0) == "reached"
    assert arrival_outcome(0.3, True, 1.0, None, 1.0) == "arrived_off_target"  # the rule asks, nobody measured


# ---------------------------------------------------------------- one tick
@pytest.mark.parametrize("kind", [DIRECTION, OFFSET])
def test_a_tick_turns_about_z_only_and_only_for_a_policy_trained_with_rotation(kind):
    cfg = ControlConfig()
    q = inverse_kinematics(np.array([255.0, 0.0, 60.0, 0.0, 90.0, 0.0]), np.zeros(6))
    out = np.array([0.0, 0.0, -30.0, 0.7, -0.5, 4.0])  # x, y rotations: noise (never in the data)
    scale = {DIRECTION: 1.0, OFFSET: 1.0}[kind]
    head = HeadSpec(kind, arrival_z_mm=17.0 if kind == OFFSET else None)
    turned = HeadSpec(kind, arrival_z_mm=head.arrival_z_mm, yaw=True)
    rec = ServoController({"coarse": Scripted(out * scale, turned)}, cfg).tick(q, Frame(IMG, 0.0, 0), None, 0.0).record
    held = ServoController({"coarse": Scripted(out * scale, head)}, cfg).tick(q, Frame(IMG, 0.0, 0), None, 0.0).record
    want = cfg.gains.coarse.angular_deg_s if kind == DIRECTION else cfg.offset.angular_gain_per_s * 4.0
    assert rec["twist_wz_deg_s"] == pytest.approx(want)  # direction: sign x gain; offset: K_ang x yaw
    assert rec["twist_wx_deg_s"] == rec["twist_wy_deg_s"] == 0.0
    assert held["twist_wx_deg_s"] == held["twist_wy_deg_s"] == held["twist_wz_deg_s"] == 0.0
    assert rec["twist_vz_mm_s"] == pytest.approx(held["twist_vz_mm_s"])  # the linear law is unchanged


# ---------------------------------------------------------------- closed loop on the sim
@pytest.mark.slow  # a 4 s offset-law descent on the sim (~4 s)
def test_offset_law_servoes_yaw_to_the_die_faces_at_rate_k():
    cfg = ControlConfig(success_yaw_threshold_deg=1.0)
    die = (262.0, -12.0, 67.0)  # faces at 67 deg: the nearest parallel yaw is -23 deg
    with open_rig(SIM) as rig:
        oracle = YawOracle(rig, die, cfg.arrival_z_mm, HeadSpec(OFFSET, arrival_z_mm=cfg.arrival_z_mm, yaw=True))
        res = run_episode(rig, {"coarse": oracle, "refine": oracle}, cfg, start_pose=BASE, die=die)
    s, df = res.summary, res.steps
    assert s["stop_reason"] == "reached" and s["final_error_mm"] < 0.1
    assert s["final_yaw_error_deg"] < 0.05
    assert s["max_joint_speed_ratio"] <= 1.0
    euler = df[["tcp_alpha_deg", "tcp_beta_deg", "tcp_gamma_deg"]].to_numpy()
    yaw = np.array([_tool_yaw(np.r_[0, 0, 0, e]) for e in euler])
    assert yaw[0] == pytest.approx(0.0, abs=1e-6) and yaw[-1] == pytest.approx(-23.0, abs=0.05)
    down = np.array([euler_xyz_to_matrix(e)[:, 0] for e in euler])
    tilt = np.degrees(np.arccos(np.clip(-down[:, 2], -1, 1)))  # the camera axis from the vertical
    assert tilt.max() < 2.0 and tilt[-1] < 0.01  # held from FK (1.65 on the way; 3.0 at the end unheld)
    left = np.abs(yaw + 23.0)
    wz = df["twist_wz_deg_s"].to_numpy()
    assert np.abs(wz[:5]).min() == pytest.approx(cfg.offset.max_angular_deg_s)  # far: the cap
    fit = (np.abs(wz) < 0.99 * cfg.offset.max_angular_deg_s) & (left > 0.05) & (df["branch"] == "cnn").to_numpy()
    assert fit.sum() >= 10
    t = df["t_s"].to_numpy()
    rate = -np.polyfit(t[fit], np.log(left[fit]), 1)[0]
    k = cfg.offset.angular_gain_per_s
    # 2.96/s for K = 3/s: the damped inverse realizes ~91 % of a commanded yaw rate, so the decay is
    # below the sampled law's -ln(1 - K dt)/dt = 3.25/s (a translation's is within 2 % of it)
    assert rate == pytest.approx(k, rel=0.10)


@pytest.mark.slow  # a 16 s direction-head descent on the sim
def test_direction_law_turns_at_its_gain_and_a_policy_without_rotation_does_not_turn():
    cfg = ControlConfig(success_yaw_threshold_deg=1.0)
    die = (250.0, 8.0, 12.0)
    results = {}
    for yaw in (True, False):
        with open_rig(SIM) as rig:
            oracle = YawOracle(rig, die, cfg.arrival_z_mm, HeadSpec(DIRECTION, yaw=yaw))
            results[yaw] = run_episode(rig, {"coarse": oracle, "refine": oracle}, cfg, start_pose=BASE, die=die)
    turned, held = results[True], results[False]
    assert turned.summary["stop_reason"] == "reached"
    assert turned.summary["final_yaw_error_deg"] < 0.2  # bang-bang at 1-2 deg/s: ~0.1 deg per tick
    wz = turned.steps["twist_wz_deg_s"].to_numpy()
    assert np.abs(wz[:20]) == pytest.approx(cfg.gains.coarse.angular_deg_s)  # the thesis's coarse yaw rate
    # not turned: 12° left but for the damped inverse's drift (policies without rotation are not held)
    assert held.summary["final_yaw_error_deg"] == pytest.approx(12.0, abs=1.0)
    assert np.all(held.steps[["twist_wx_deg_s", "twist_wy_deg_s", "twist_wz_deg_s"]].to_numpy() == 0.0)
    assert held.summary["stop_reason"] == "arrived_off_target"  # the yaw rule refuses it, the position is fine
    assert held.summary["final_error_mm"] < cfg.success_threshold_mm


def test_the_report_carries_the_final_yaw_error(tmp_path):
    import json

    import pandas as pd

    from servonet.control import EpisodeResult, summarize
    from servonet.evaluation.metrics import aggregate, episode_metrics
    from servonet.evaluation.report import write_report

    def episode(tool_yaw: float, die_yaw: float, rule: float | None) -> EpisodeResult:
        euler = yawed_pose(np.array([0.0, 0.0, 0.0, 0.0, 90.0, 0.0]), tool_yaw)[3:]
        n = 5
        steps = pd.DataFrame(
            {
                "t_s": 0.05 * np.arange(n),
                "tcp_x_mm": 255.0,
                "tcp_y_mm": 0.0,
                "tcp_z_mm": np.linspace(60.0, 17.0, n),
                "tcp_alpha_deg": euler[0],
                "tcp_beta_deg": euler[1],
                "tcp_gamma_deg": euler[2],
                "safety_status": 0,
                "speed_ratio_cmd": 0.1,
                "speed_ratio_raw": 0.1,
                "manipulability": 0.2,
                "kappa": 3.0,
                "branch": "cnn",
                "network": "refine",
            }
        )
        s = summarize(
            steps,
            "arrived",
            np.array([255.2, 0.0]),
            0.0,
            success_threshold_mm=1.0,
            target_yaw_deg=die_yaw,
            success_yaw_threshold_deg=rule,
        )
        return EpisodeResult(steps, s)

    pairs = [(0.0, 90.5), (10.0, 10.0), (20.0, 112.0), (-30.0, 58.0), (5.0, 5.0)]  # errors 0.5, 0, 2, 2, 0
    rows = pd.DataFrame([episode_metrics(episode(t, d, None), 5.0) for t, d in pairs])
    np.testing.assert_allclose(rows["final_yaw_error_deg"], [0.5, 0.0, 2.0, 2.0, 0.0], atol=1e-9)
    agg = aggregate(rows)
    assert agg["final_yaw_error_deg"]["median"] == pytest.approx(0.5)
    assert agg["final_yaw_error_deg"]["p95"] == pytest.approx(2.0) and agg["success_rate"] == 1.0
    ruled = pd.DataFrame([episode_metrics(episode(t, d, 1.0), 5.0) for t, d in pairs])
    assert ruled["success"].tolist() == [True, True, False, False, True]  # the yaw rule at 1 deg
    assert set(ruled.loc[~ruled["success"], "stop_reason"]) == {"arrived_off_target"}
    rows["baseline"], rows["scenario"] = "two_network", "nominal"
    write_report(rows, tmp_path, threshold_mm=1.0)
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["final_yaw_error_deg"]["p95"] == pytest.approx(2.0)
    md = (tmp_path / "report.md").read_text()
    assert "final yaw error median / p95 (deg)" in md and "| 0.5 / 2 |" in md


def test_an_episode_that_servoes_yaw_checks_the_turned_arrival_before_motion():
    from servonet.control.targets import episode_targets
    from servonet.workspace import WorkspaceConfig, check_targets

    cfg, ws = ControlConfig(), WorkspaceConfig()
    plain = episode_targets("", BASE, [(262.0, -12.0)], cfg, ws)
    turned = episode_targets("", BASE, [(262.0, -12.0)], cfg, ws, die_yaw_deg=67.0)
    assert len(turned) == len(plain) + 1
    last = turned[-1]
    assert "turned -23.0 deg" in last.label and last.approach_from == tuple(BASE)
    assert _tool_yaw(last.pose) == pytest.approx(-23.0) and last.pose[:3] == (262.0, -12.0, cfg.arrival_z_mm)
    check_targets(turned, ws)  # the region's arrivals stay reachable turned to +-45
