"""Evaluation metrics, placements and the report, on hand-made traces (no sim)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from servonet.control import EpisodeResult, SafetyStatus, summarize
from servonet.errors import ConfigError
from servonet.evaluation.config import RegionConfig, SamplingConfig
from servonet.evaluation.metrics import aggregate, episode_metrics
from servonet.evaluation.placements import draw_placements, read_placements, write_placements
from servonet.evaluation.report import write_report


def _line_episode(end_xy, die_xy, n=11, reached=True, tcp=None):
    """Straight descent from (255, 0, 190) to (end_xy, 17) in n ticks of 0.05 s, summarized by control.

    Stopped at z_a when ``reached``; success radius 1 mm.
    """
    if tcp is None:
        start = np.array([255.0, 0.0, 190.0])
        end = np.array([*end_xy, 17.0])
        tcp = start + np.linspace(0, 1, n)[:, None] * (end - start)
    n = len(tcp)
    status = np.zeros(n, dtype=int)
    status[4] = status[6] = int(SafetyStatus.JOINT_LIMIT)
    status[7] = int(SafetyStatus.SINGULARITY_DECEL | SafetyStatus.SPEED_SCALED)
    ratio = np.zeros(n)
    ratio[3] = 0.5
    steps = pd.DataFrame(
        {
            "t_s": 10.0 + 0.05 * np.arange(n),
            "tcp_x_mm": tcp[:, 0],
            "tcp_y_mm": tcp[:, 1],
            "tcp_z_mm": tcp[:, 2],
            "tcp_alpha_deg": 0.0,
            "tcp_beta_deg": 90.0,
            "tcp_gamma_deg": 0.0,
            "safety_status": status,
            "speed_ratio_cmd": ratio,
            "speed_ratio_raw": ratio * 2,
            "manipulability": np.linspace(0.3, 0.1, n),
            "kappa": np.linspace(3.0, 9.0, n),
            "branch": "cnn",
            "network": ["coarse"] * (n - 3) + ["refine"] * 3,
        }
    )
    target = None if die_xy is None else np.asarray(die_xy, float)
    summary = summarize(steps, "arrived" if reached else "time_limit", target, 10.0, success_threshold_mm=1.0)
    return EpisodeResult(steps, summary)


def test_episode_metrics_numbers():
    m = episode_metrics(_line_episode((258.0, 4.0), (255.0, 0.0)), 5.0)
    assert m["final_error_mm"] == pytest.approx(5.0)
    assert (m["final_dx_mm"], m["final_dy_mm"]) == pytest.approx((3.0, 4.0))
    assert m["handover_error_mm"] == pytest.approx(0.9 * 5.0)  # first tick at z <= 40: 9 of 10 steps down
    # stopped at z_a 5 mm from the die: not reached (the success rule), its own stop reason
    assert m["success"] is False and m["reached"] is False and m["stop_reason"] == "arrived_off_target"
    assert m["path_length_mm"] == pytest.approx(np.sqrt(3**2 + 4**2 + 173**2))
    assert m["max_travel_mm"] == pytest.approx(m["path_length_mm"])
    assert np.isnan(m["time_to_target_s"])
    assert m["max_joint_speed_ratio"] == pytest.approx(0.5)
    assert m["min_manipulability"] == pytest.approx(0.1)
    assert m["max_kappa"] == pytest.approx(9.0) and m["refine_steps"] == 3
    assert m["safety_events"] == 4
    assert m["safety_codes"] == "JOINT_LIMIT:2;SINGULARITY_DECEL:1;SPEED_SCALED:1"
    ok = episode_metrics(_line_episode((255.6, 0.8), (255.0, 0.0)), 5.0)
    assert ok["final_error_mm"] == pytest.approx(1.0) and ok["success"] is True and ok["stop_reason"] == "reached"
    assert ok["time_to_target_s"] == pytest.approx(0.5)
    late = episode_metrics(_line_episode((255.6, 0.8), (255.0, 0.0), reached=False), 5.0)
    assert late["success"] is False and np.isnan(late["time_to_target_s"])


def test_blank_episode_success_is_about_travel():
    tcp = np.array([[255, 0, 190], [256, 0, 190], [257, 1, 190], [258, 0, 190]] + [[255, 0, 186]] * 7, dtype=float)
    still = _line_episode(None, None, tcp=tcp, reached=False)
    m = episode_metrics(still, 5.0)
    assert np.isnan(m["final_error_mm"]) and m["success"] is True and m["max_travel_mm"] == pytest.approx(4.0)
    assert episode_metrics(still, 3.9)["success"] is False


def test_aggregate_quantiles_and_rates():
    errs = np.arange(1, 21, dtype=float) / 10.0  # 0.1 .. 2.0 mm
    rows = pd.DataFrame(
        [episode_metrics(_line_episode((255.0 + e, 0.0), (255.0, 0.0)), 5.0) for e in errs]
        + [episode_metrics(_line_episode((255.0, 0.0), None), 5.0)]
    )
    agg = aggregate(rows)
    assert agg["episodes"] == 21
    assert agg["success_rate"] == pytest.approx(10 / 21)  # 0.1..1.0 mm succeed, blank travelled 173 mm
    assert agg["final_error_mm"]["median"] == pytest.approx(np.median(errs))
    assert agg["final_error_mm"]["p95"] == pytest.approx(np.percentile(errs, 95))
    assert agg["final_error_mm"]["max"] == pytest.approx(2.0)
    assert agg["safety_events"] == 21 * 4


def test_draw_placements_seeded_and_inside_windows():
    s = SamplingConfig()
    starts = [[255, -60, 195, 0, 90, 0], [255, 0, 195, 0, 90, 0], [255, 30, 195, 0, 90, 0]]
    a = draw_placements(300, s, starts, seed=7)
    assert a == draw_placements(300, s, starts, seed=7)
    assert a != draw_placements(300, s, starts, seed=8)
    for i, p in enumerate(a):
        assert p.start_pose[1] == starts[i % 3][1]
        assert 235 <= p.die_x_mm <= 275 and -60 <= p.die_y_mm <= 60
        assert abs(p.die_y_mm - p.start_pose[1]) <= 60 + 1e-9
    ys = np.array([p.die_y_mm for p in a[0::3]])  # start y = -60: die y in [-60, 0]
    assert ys.max() <= 0.0 and ys.min() < -50 and ys.max() > -10
    with pytest.raises(ConfigError, match="do not overlap"):
        draw_placements(3, SamplingConfig(relative=RegionConfig([-1, 1], [-1, 1])), [[255, 200, 195, 0, 90, 0]], 0)


def test_placements_file_roundtrip_and_errors(tmp_path):
    pl = draw_placements(5, SamplingConfig(), [[255, 0, 190, 0, 90, 0]], seed=1)
    f = write_placements(tmp_path / "p.csv", pl)
    back = read_placements(f)
    assert [b.seed for b in back] == [p.seed for p in pl]
    assert np.allclose([b.die_x_mm for b in back], [p.die_x_mm for p in pl])
    assert back[0].start_pose == (*pl[0].start_pose[:3], 0.0, 90.0, 0.0)
    no_seed = tmp_path / "n.csv"
    no_seed.write_text("start_x,start_y,start_z,die_x,die_y,die_yaw\n255,0,190,256,2,5\n255,0,190,254,-2,0\n")
    assert [p.seed for p in read_placements(no_seed)] == [0, 1]
    assert read_placements(no_seed)[0].die_yaw_deg == 5.0
    bad = {
        "missing.csv": ("die_x,die_y,start_x,start_y,start_z\n1,2,3,4,5\n", r"missing columns \['die_yaw'\]"),
        "unknown.csv": ("die_x,die_y,die_yaw,start_x,start_y,start_z,dy\n1,2,3,4,5,6,7\n", r"unknown columns \['dy'\]"),
        "nan.csv": ("die_x,die_y,die_yaw,start_x,start_y,start_z\n1,2,3,4,5,6\n1,nan,3,4,5,6\n", "row 3, column die_y"),
        "text.csv": ("die_x,die_y,die_yaw,start_x,start_y,start_z\n1,2,3,4,x5,6\n", "row 2, column start_y: 'x5'"),
        "seed.csv": ("die_x,die_y,die_yaw,start_x,start_y,start_z,seed\n1,2,3,4,5,6,1.5\n", "column seed"),
        "empty.csv": ("", "empty file"),
        "header.csv": ("die_x,die_y,die_yaw,start_x,start_y,start_z\n", "no rows"),
    }
    for name, (text, msg) in bad.items():
        (tmp_path / name).write_text(text)
        with pytest.raises(ConfigError, match=msg) as ei:
            read_placements(tmp_path / name)
        assert name in str(ei.value)
    with pytest.raises(ConfigError, match="does not exist"):
        read_placements(tmp_path / "nope.csv")


def test_write_report_files(tmp_path):
    rows = []
    for b, off in (("two-network", 0.3), ("coarse-only", 4.0)):
        for s in ("nominal", "start_y"):
            for k in range(4):
                m = episode_metrics(_line_episode((255.0 + off * (k + 1) / 4, 0.0), (255.0, 0.0)), 5.0)
                rows.append({"baseline": b, "scenario": s, "die_x": 255.0, "die_y": 0.0, **m})
    report = write_report(pd.DataFrame(rows), tmp_path, 1.0, {"command": "servonet-evaluate x"})
    on_disk = json.loads((tmp_path / "report.json").read_text())
    assert on_disk["baseline"] == "two-network" and on_disk["episodes"] == 8
    assert on_disk["success_rate"] == 1.0
    assert on_disk["final_error_mm"]["max"] == pytest.approx(0.3)
    assert on_disk["by_baseline"]["coarse-only"]["success_rate"] == 0.25
    assert len(on_disk["groups"]) == 4 and on_disk["command"] == "servonet-evaluate x"
    md = (tmp_path / "report.md").read_text()
    assert "| two-network | start_y | 4 | 100.0 % |" in md and "| coarse-only | nominal | 4 | 25.0 % |" in md
    for p in report["plots"]:
        assert (tmp_path / p).stat().st_size > 5000
    assert len(pd.read_csv(tmp_path / "episodes.csv")) == 16
