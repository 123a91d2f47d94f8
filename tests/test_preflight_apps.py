"""Every app checks its targets before the first motion.

Refusals name the point, joint and range, and the arm never moved (no MovePose, MoveLin or
velocity command reached the simulated robot).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from conftest import compose_app
from servonet.conf import CONF_DIR
from servonet.control import ControlConfig, GainConfig, GainsConfig, run_episode
from servonet.data.grid import grid_targets
from servonet.errors import ReachabilityError
from servonet.evaluation.plan import check_plan, scenario_placements
from servonet.evaluation.runner import evaluate
from servonet.rig import Rig, open_rig
from servonet.sim import SimRobot
from servonet.workspace import check_targets, table_floor

SIM = {"robot": {"kind": "sim"}, "camera": {"kind": "sim"}, "world": {}, "force_sensor": {"kind": "none"}}


@pytest.fixture
def motions(monkeypatch):
    """Records every motion command the simulated robot receives."""
    sent: list[str] = []
    for name in ("move_pose", "move_lin", "move_joints", "move_joints_vel"):
        original = getattr(SimRobot, name)

        def spy(self, *args, _name=name, _original=original, **kwargs):
            sent.append(_name)
            return _original(self, *args, **kwargs)

        monkeypatch.setattr(SimRobot, name, spy)
    return sent


# ------------------------------------------------------------------ grids
GRIDS = [["grid=coarse"], ["grid=refine"]] + [
    [f"grid={'refine' if 'refine' in p.stem else 'coarse'}", f"+demo={p.stem}"]
    for p in sorted((Path(CONF_DIR) / "demo").glob("collect_*.yaml"))
]


@pytest.mark.slow  # IK over every cell of each shipped grid
@pytest.mark.parametrize("overrides", GRIDS, ids=[" ".join(o) for o in GRIDS])
def test_every_shipped_grid_and_demo_preset_is_reachable(overrides):
    cfg = compose_app("collect", [*overrides, "out=x"])
    grid = OmegaConf.to_object(cfg.grid)
    ws = OmegaConf.to_object(cfg.workspace)
    report = check_targets(grid_targets(grid, table_floor(ws)), ws)
    assert report.checked == 3 * grid.rows * grid.cols
    assert report.worst.margin_deg >= ws.joint_margin_deg


@pytest.mark.slow  # composes and checks a whole grid
def test_collect_refuses_the_thesis_grid_before_anything_moves(tmp_path, motions):
    from servonet.data.collect import collect

    out = tmp_path / "data"
    cfg = compose_app("collect", ["grid=coarse", "grid.center_x_mm=230", f"out={out}", "progress=false", "workers=1"])
    with pytest.raises(ReachabilityError) as ei:
        collect(cfg)
    msg = str(ei.value)
    assert msg.startswith("coarse grid cell (0, 2) hover [215.0, -40.0, 17.0] needs J5 = -115.1 deg, outside its")
    assert "range [-115, 115]" in msg and "nothing was moved" in msg and ei.value.joint == 5
    assert motions == [] and not out.exists()  # no rig was opened, no folder made


def test_collect_refuses_an_arrival_height_below_the_table(tmp_path, motions):
    from servonet.data.collect import collect

    cfg = compose_app("collect", ["grid=refine", "grid.z_arrival_mm=2", f"out={tmp_path / 'd'}", "progress=false"])
    with pytest.raises(ReachabilityError, match=r"grid.z_arrival_mm=2 mm is below the table floor z = 5 mm"):
        collect(cfg)
    assert motions == []


# ------------------------------------------------------------------ evaluate
@pytest.mark.slow  # IK and approach lines for every default placement
def test_default_scenarios_and_baselines_are_reachable():
    cfg = compose_app("evaluate", ["scenario=all", "baseline=all", "episodes=30", "out=x"])
    scenarios = {n: OmegaConf.to_object(s) for n, s in cfg.scenarios.items()}
    plan = {n: scenario_placements(cfg, n, s) for n, s in scenarios.items()}
    baselines = [(n, OmegaConf.to_object(b)) for n, b in cfg.baselines.items()]
    report = check_plan(cfg, scenarios, plan, baselines)
    assert report.worst.margin_deg >= 1.0
    # the z = 300 scenarios cross q5 = 0 on purpose: reported, not refused
    assert any("start_z300_dls" in w and "crosses a singularity" in w for w in report.warnings)


def test_evaluate_refuses_an_unreachable_placements_file_before_any_motion(tmp_path, motions):
    csv = tmp_path / "placements.csv"
    csv.write_text(
        "die_x,die_y,die_yaw,start_x,start_y,start_z\n255,0,0,255,0,190\n225,0,0,255,0,190\n228,0,0,255,0,190\n"
    )
    cfg = compose_app("evaluate", [f"placements={csv}", f"out={tmp_path / 'eval'}", "progress=false"])
    with pytest.raises(ReachabilityError) as ei:
        evaluate(cfg)
    assert str(ei.value).startswith(
        f"placements file {csv} row 3: arrival [225.0, 0.0, 17.0] needs J5 = -116.9 deg, outside its range "
        "[-115, 115] (margin 1 deg) (2 of "
    )
    assert motions == []
    assert not (tmp_path / "eval").exists()  # nothing written: the same out= takes the corrected file


def test_evaluate_refuses_a_start_pose_below_the_floor(tmp_path, motions):
    csv = tmp_path / "placements.csv"
    csv.write_text("die_x,die_y,die_yaw,start_x,start_y,start_z\n255,0,0,230,0,2\n")
    cfg = compose_app("evaluate", [f"placements={csv}", f"out={tmp_path / 'eval'}", "progress=false"])
    with pytest.raises(ReachabilityError, match=r"row 2: start \[230.0, 0.0, 2.0\] is below the floor z = 14 mm"):
        evaluate(cfg)
    assert motions == []
    assert not (tmp_path / "eval").exists()


# ------------------------------------------------------------------ servo
@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        # issue 13: this start took the TCP to z = 2 mm and ended "reached=True, error 8 mm"
        (
            ["start=[230,0,2,0,90,0]"],
            r"^start \[230.0, 0.0, 2.0\] is below the floor z = 14 mm \(control.arrival_z_mm=17",
        ),
        # issue 13: z_a = -50 drove the TCP to z = -42.5 mm with no safety event
        (["control.arrival_z_mm=-50"], r"^control.arrival_z_mm=-50 mm is below the table floor z = 5 mm"),
        (["die=[225,0,0]"], r"^arrival \[225.0, 0.0, 17.0\] needs J5 = -116.9 deg, outside its range \[-115, 115\]"),
        (
            ["events=moving_die", "events.die_moves.0.die=[215,0,0]"],
            r"^arrival after die move 1 \[215.0, 0.0, 17.0\] needs J5 = -122.1 deg",
        ),
    ],
)
def test_servo_refuses_before_loading_or_moving(tmp_path, motions, overrides, message):
    from servonet.apps.servo import servo

    cfg = compose_app("servo", ["policy.coarse=/nonexistent", f"out={tmp_path / 'run'}", *overrides])
    with pytest.raises(ReachabilityError, match=message):
        servo(cfg)
    assert motions == []


# ------------------------------------------------------------------ twin
def test_twin_refuses_an_unreachable_die_before_serving(motions):
    from servonet.twin import open_twin

    cfg = compose_app("twin", ["port=0", "mjpeg_port=null", "die=[225,0,0]"])
    msg = r"^twin die arrival \[225.0, 0.0, 17.0\] needs J5 = -116.9 deg"
    with pytest.raises(ReachabilityError, match=msg), open_twin(cfg):
        pass
    assert motions == []


# ------------------------------------------------------------------ run_episode and the success rule
class Down:
    """Straight down, whatever the frame shows."""

    def predict(self, image):
        return np.array([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])


def test_run_episode_refuses_an_unreachable_die_and_the_arm_stays(motions):
    with open_rig(SIM) as rig:
        q0 = rig.robot.joints_deg()
        with pytest.raises(ReachabilityError, match=r"^arrival \[225.0, 0.0, 17.0\] needs J5"):
            run_episode(rig, Down(), ControlConfig(), start_pose=[255.0, 0, 190, 0, 90, 0], die=(225.0, 0.0, 0.0))
        np.testing.assert_array_equal(rig.robot.joints_deg(), q0)
    assert motions == []


def _episode(die_xy, world=True):
    cfg = ControlConfig(gains=GainsConfig(coarse=GainConfig(40.0, 2.0)))
    with open_rig(SIM) as rig:
        if not world:  # the hardware path: no world to measure the die
            rig = Rig(rig.robot, rig.camera, None, rig.clock, world=None, prompt=lambda message: None)
        return run_episode(rig, Down(), cfg, start_pose=[255.0, 0.0, 60.0, 0.0, 90.0, 0.0], die=(*die_xy, 0.0)).summary


@pytest.mark.slow  # closed-loop episodes
def test_reached_means_the_success_rule():
    on = _episode((255.0, 0.0))
    assert on["stop_reason"] == "reached" and on["reached"] is True and on["final_error_mm"] < 1.0
    # stopped at z_a ~45 mm from the die: today this ended "reached=True"
    off = _episode((275.0, 40.0))
    assert off["stop_reason"] == "arrived_off_target" and off["reached"] is False
    assert off["final_error_mm"] == pytest.approx(np.hypot(20.0, 40.0), abs=1.0)
    assert off["final_tcp_pose"][2] <= 17.0 and off["time_to_target_s"] is None
    blind = _episode((255.0, 0.0), world=False)
    assert blind["stop_reason"] == "arrived_unverified" and blind["reached"] is None
    assert blind["final_error_mm"] is None


def test_servo_exit_code_and_outcome_line():
    from servonet.apps.servo import EXIT_NOT_REACHED, exit_code, outcome_line

    off = {"stop_reason": "arrived_off_target", "final_error_mm": 126.3, "success_threshold_mm": 1.0}
    assert exit_code(off) == EXIT_NOT_REACHED == 3
    assert outcome_line(off) == "stopped at z_a 126.30 mm from the die (success needs <= 1 mm): not reached"
    assert exit_code({"stop_reason": "reached"}) == 0 and exit_code({"stop_reason": "arrived_unverified"}) == 0
    assert "unknown" in outcome_line({"stop_reason": "arrived_unverified", "success_threshold_mm": 1.0})
    assert exit_code({"stop_reason": "safety"}) == 3


# ------------------------------------------------------------------ mount calibration (issue 11)
def test_evaluate_refuses_unreachable_mount_calibration_views():
    cfg = compose_app("evaluate", ["scenario=vary_mount", "baseline=two_network", "episodes=2", "out=x"])
    scenarios = {n: OmegaConf.to_object(s) for n, s in cfg.scenarios.items()}
    plan = {n: scenario_placements(cfg, n, s) for n, s in scenarios.items()}
    baselines = [(n, OmegaConf.to_object(b)) for n, b in cfg.baselines.items()]
    check_plan(cfg, scenarios, plan, baselines, (17.0, 25.0, 33.0))  # the demo reference's heights
    with pytest.raises(ReachabilityError, match=r"^mount calibration view \[255.0, 0.0, 500.0\]"):
        check_plan(cfg, scenarios, plan, baselines, (17.0, 25.0, 500.0))


def _with_reference(policy: Path, tmp_path: Path) -> Path:
    """A copy of ``policy`` whose policy.json has a reference view (the nominal sim's goal view)."""
    import json
    import shutil

    out = tmp_path / "with_reference"
    shutil.copytree(policy, out)
    meta = json.loads((out / "policy.json").read_text())
    meta["reference_view"] = {
        "heights_mm": [17.0, 25.0, 33.0],
        "u_px": [319.5, 319.5, 319.5],
        "v_px": [239.5, 239.5, 239.5],
        "area_px": [1.0e5, 7.0e4, 5.0e4],
        "count": [100, 100, 100],
        "spread_px": [0.5, 0.5, 0.5],
        "image_hw": [480, 640],
        "detect": {"value_min": 170, "saturation_max": 60, "min_area_px": 30, "morph_kernel_px": 3},
    }
    (out / "policy.json").write_text(json.dumps(meta))
    return out


@pytest.mark.slow  # tiny_policies
def test_mount_calibration_refusals_before_any_motion(tiny_policies, tmp_path, motions):
    from servonet.apps.calibrate import calibrate
    from servonet.apps.servo import servo
    from servonet.errors import ConfigError, PolicyError
    from servonet.vision.mount import MountCorrection

    pols = [f"policy.coarse={tiny_policies.coarse}", f"policy.refine={tiny_policies.refine}"]
    cfg = compose_app("evaluate", ["scenario=vary_mount", "baseline=two_network", "episodes=1", *pols, "out=x"])
    cfg.out = str(tmp_path / "eval")
    with pytest.raises(PolicyError, match=r"the refine policy in .* has no reference_view in policy.json"):
        evaluate(cfg)
    out = tmp_path / "mount.json"
    refine = _with_reference(tiny_policies.refine, tmp_path)
    far = compose_app("calibrate", [f"policy={refine}", "die_xy_mm=[225,0]", f"out={out}"])
    with pytest.raises(ReachabilityError, match=r"^mount calibration goal \[225.0, 0.0, 17.0\] needs J5"):
        calibrate(far)
    MountCorrection((1.0, 2.0), (30.0, 40.0), 10.0, (17.0, 25.0), 0.1, (240, 320)).save(out)
    run = ["policy.coarse=" + str(tiny_policies.coarse), f"out={tmp_path / 'run'}", f"control.mount_correction={out}"]
    with pytest.raises(ConfigError, match=r"measured on 320x240 frames, the camera gives 640x480"):
        servo(compose_app("servo", run))
    with pytest.raises(ConfigError, match=r"no such file"):
        servo(compose_app("servo", [*run[:2], f"control.mount_correction={tmp_path / 'none.json'}"]))
    assert motions == []


@pytest.mark.slow  # tiny_policies, a calibration on the sim rig
def test_calibrate_app_writes_a_correction_that_vanishes_for_the_nominal_mount(tiny_policies, tmp_path, capsys):
    from servonet.apps.calibrate import calibrate
    from servonet.vision.mount import MountCorrection

    out = tmp_path / "cal" / "mount.json"
    refine = _with_reference(tiny_policies.refine, tmp_path)
    calibrate(compose_app("calibrate", [f"policy={refine}", f"out={out}"]))
    c = MountCorrection.load(out)
    assert "mount correction: shift = a + b / (z + " in capsys.readouterr().out
    # the nominal mount sees the die at the centre, like the reference: no shift at any height
    for z in (17.0, 40.0, 190.0):
        assert np.abs(c.shift_px(z)).max() < 0.6
    assert 17.0 + c.depth_offset_mm == pytest.approx(27.0, abs=1.5)  # lens 26 mm above the TCP, die top 16 mm
