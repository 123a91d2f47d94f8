"""End-to-end episodes on the simulated rig with exported tiny policies."""

import json

import numpy as np
import pandas as pd
import pytest

from servonet.control import ControlConfig, SafetyStatus, run_episode
from servonet.deploy import Policy
from servonet.errors import PolicyError, RobotError
from servonet.rig import open_rig

pytestmark = pytest.mark.slow  # every test here uses a heavy fixture (the fast lane skips the module)

SIM = {"robot": {"kind": "sim"}, "camera": {"kind": "sim"}, "world": {}, "force_sensor": {"kind": "none"}}
START = [236.0, 4.0, 52.0, 0.0, 90.0, 0.0]


@pytest.fixture(scope="module")
def policies(tiny_policies):
    return {"coarse": Policy.load(tiny_policies.coarse), "refine": Policy.load(tiny_policies.refine)}


@pytest.mark.slow
def test_episode_reaches_z_a_switching_networks(policies):
    with open_rig(SIM) as rig:
        res = run_episode(rig, policies, ControlConfig(), start_pose=START, die=(238.0, 2.0, 0.0))
        world_error = rig.world.tcp_die_error_mm()
        q_end = rig.robot.joints_deg()
    s, df = res.summary, res.steps
    # stopped at z_a; reached only under the success rule (the tiny nets head mostly straight down)
    assert s["stop_reason"] == ("reached" if s["final_error_mm"] <= 1.0 else "arrived_off_target")
    assert s["reached"] == (s["stop_reason"] == "reached") and s["success_threshold_mm"] == 1.0
    assert df["tcp_z_mm"].iloc[-1] <= 17.0 and df["tcp_z_mm"].iloc[-2] > 17.0
    # TCP-die xy error from the table agrees with the world's own measure (arm at rest at the end)
    assert s["final_error_mm"] == pytest.approx(world_error, abs=0.05)
    np.testing.assert_allclose(df[[f"q{i}" for i in range(1, 7)]].iloc[-1], q_end, atol=0.05)
    z, net = df["tcp_z_mm"].to_numpy(), df["network"].to_numpy()
    cnn = df["branch"] == "cnn"
    assert set(net[cnn & (z > 41.0)]) == {"coarse"} and set(net[cnn & (z < 39.0)]) == {"refine"}
    assert s["network_steps"]["coarse"] > 0 and s["network_steps"]["refine"] > 0
    assert 0 < s["max_joint_speed_ratio"] <= 1.0
    assert s["steps"] == len(df) and s["duration_s"] == pytest.approx(df["t_s"].iloc[-1] - df["t_s"].iloc[0])
    # loop period on the sim clock
    assert np.diff(df["t_s"]).mean() == pytest.approx(0.05, abs=1e-6)
    assert s["min_manipulability"] > 0 and s["path_length_mm"] >= 52.0 - 17.0 - 1.0
    for key in ("capture", "inference", "kinematics", "command"):
        assert res.timing[key]["p99_ms"] >= res.timing[key]["p50_ms"] >= 0
    assert res.timing["ticks"] == len(df)


class FailingRobot:
    """Delegates to the sim robot; move_joints_vel raises after ``n_ok`` commands."""

    def __init__(self, robot, n_ok):
        self._robot, self._left, self.stopped = robot, n_ok, 0

    def move_joints_vel(self, qdot):
        if self._left <= 0:
            raise RobotError("velocity command refused", code=3005)
        self._left -= 1
        self._robot.move_joints_vel(qdot)

    def stop(self):
        self.stopped += 1
        self._robot.stop()

    def __getattr__(self, name):
        return getattr(self._robot, name)


def test_command_failure_halts_the_run(policies):
    with open_rig(SIM) as rig:
        rig.robot.move_pose(START)
        rig.robot.wait_idle(30)
        rig.robot = robot = FailingRobot(rig.robot, n_ok=5)
        res = run_episode(rig, policies, ControlConfig())
    assert res.summary["stop_reason"] == "command_failed" and res.summary["steps"] == 6
    last = res.steps.iloc[-1]
    assert int(last["safety_status"]) & int(SafetyStatus.COMMAND_FAILED) and "3005" in last["error"]
    assert robot.stopped >= 1
    assert res.summary["safety_events"]["COMMAND_FAILED"] == 1


class FrozenCamera:
    """Hands out the same (ageing) frame forever."""

    def __init__(self, camera):
        self._frame = camera.read()
        self.size_hw = camera.size_hw

    def read(self):
        return self._frame

    def close(self):
        pass


def test_frozen_camera_gives_zero_commands(policies):
    with open_rig(SIM) as rig:
        rig.robot.move_pose(START)
        rig.robot.wait_idle(30)
        rig.camera = FrozenCamera(rig.camera)
        z0 = rig.robot.pose()[2]
        res = run_episode(rig, policies, ControlConfig(), max_steps=20)
        z1 = rig.robot.pose()[2]
    stale = (res.steps["safety_status"].to_numpy() & int(SafetyStatus.STALE_FRAME)) != 0
    assert stale.sum() >= 15  # every tick once the frame is > 4 dt old (control.safety.stale_frame_periods)
    cmd = res.steps[[f"qdot_cmd{i}" for i in range(1, 7)]].to_numpy()
    assert not np.any(cmd[stale])
    assert abs(z1 - z0) < 3.0  # the arm moved only until the frame was 4 dt old (~2.4 mm)


def test_policy_mismatch_fails_before_the_arm_moves(policies):
    class WrongCamera:
        size_hw = (720, 1280)

        def read(self):
            raise AssertionError("must not be read")

        def close(self):
            pass

    with open_rig(SIM) as rig:
        q0 = rig.robot.joints_deg()
        rig.camera = WrongCamera()
        with pytest.raises(PolicyError, match="1280x720"):
            run_episode(rig, policies, ControlConfig(), start_pose=START)
        np.testing.assert_array_equal(rig.robot.joints_deg(), q0)


@pytest.mark.slow
def test_servo_app_with_push_writes_the_record(tiny_policies, tmp_path, deploy_mlflow_uri):
    from conftest import compose_app
    from servonet.apps.servo import servo

    out = tmp_path / "run"
    cfg = compose_app(
        "servo",
        [
            f"policy.coarse={tiny_policies.coarse}",
            f"policy.refine={tiny_policies.refine}",
            f"start=[{','.join(str(v) for v in START)}]",
            "die=[238,2,0]",
            f"out={out}",
            "events=push",
            "force_sensor=sim",
            "events.pushes.0.t_start_s=0.5",
            "events.pushes.0.t_end_s=1.5",
            f"record.tracking_uri={deploy_mlflow_uri}",
        ],
    )
    servo(cfg)
    for name in (
        "steps.csv",
        "steps.parquet",
        "summary.json",
        "timing.json",
        "endoscope.mp4",
        "scene.mp4",
        "config.yaml",
        "plots/tcp_path.png",
        "plots/joint_speeds.png",
        "plots/branch_timeline.png",
    ):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stop_reason"] in ("reached", "arrived_off_target") and summary["mlflow_run_id"]
    assert summary["reached"] == (summary["final_error_mm"] <= 1.0)
    assert summary["policies"]["refine"]["source"] == str(tiny_policies.refine)
    df = pd.read_parquet(out / "steps.parquet")
    assert len(df) == summary["steps"] and set(df["branch"]) >= {"cnn", "admittance", "arrived"}
    # push: 3 N along base +y for 1 s -> yields at F/D = 30 mm/s: ~25-32 mm sideways
    adm = df[df["branch"] == "admittance"]
    dy = adm["tcp_y_mm"].iloc[-1] - adm["tcp_y_mm"].iloc[0]
    assert 20.0 < dy < 33.0
    assert adm["wrench_fy_n"].max() == pytest.approx(3.0, abs=0.05)  # base-frame wrench recorded
    import mlflow

    run = mlflow.MlflowClient(deploy_mlflow_uri).get_run(summary["mlflow_run_id"])
    assert run.data.metrics["steps"] == summary["steps"]
    assert run.data.metrics["loop_period_median_ms"] == pytest.approx(50.0)  # the measured loop period, sim clock
    assert json.loads((out / "timing.json").read_text())["loop_period"]["p95_ms"] == pytest.approx(50.0)


class SlowClock:
    """A wall-like clock: time passes while the loop computes (0.08 s per camera read)."""

    def __init__(self):
        self.t, self.sleeps = 0.0, []

    def now(self):
        return self.t

    def sleep(self, d):
        self.sleeps.append(d)
        self.t += max(d, 0.0)


def test_overrunning_ticks_are_skipped_keeping_the_cadence(policies):
    from servonet.devices import Frame
    from servonet.kinematics import inverse_kinematics

    clock = SlowClock()
    q = inverse_kinematics(np.array(START), np.zeros(6))

    class Robot:
        def set_vel_timeout(self, s):
            self.timeout = s

        def joints_deg(self):
            return q

        def move_joints_vel(self, v):
            pass

        def stop(self):
            pass

    class Camera:
        size_hw = (480, 640)

        def read(self):
            clock.t += 0.08  # capture + compute take longer than dt = 0.05
            return Frame(np.zeros((480, 640, 3), np.uint8), clock.t, 0)

    class Rig:
        robot, camera, force_sensor, world = Robot(), Camera(), None, None

    Rig.clock = clock
    res = run_episode(Rig(), policies, ControlConfig(), max_steps=6)
    assert Rig.robot.timeout == pytest.approx(0.125)  # 2.5 loop periods
    assert res.timing["late_ticks"] == 5
    # the run ends on the stop that was sent (max_steps ends between ticks), after the last tick
    assert res.steps["branch"].iloc[-1] == "stop" and res.steps["t_s"].iloc[-1] >= res.steps["t_s"].iloc[-2]
    # every tick starts on the 50 ms grid (missed slots skipped, no burst of catch-up ticks)
    t = res.steps["t_s"].to_numpy()[:-1]
    np.testing.assert_allclose(t / 0.05, np.round(t / 0.05), atol=1e-9)
    # the record's measured period: 80 ms of work per tick puts each tick on the next free slot, 100 ms
    period = res.summary["timing"]["loop_period"]
    assert period["target_ms"] == 50.0 and period["median_ms"] == pytest.approx(100.0) == period["p95_ms"]
    assert np.all(np.diff(t) >= 0.05 - 1e-9)
    assert res.summary["final_error_mm"] is None  # no world on this rig


def test_nan_from_the_network_stops_the_episode(policies):
    class NaNAfter:
        def __init__(self, inner, n):
            self.inner, self.n = inner, n

        def predict(self, image):
            self.n -= 1
            return self.inner.predict(image) if self.n >= 0 else np.full(6, np.nan)

    with open_rig(SIM) as rig:
        rig.robot.move_pose(START)
        rig.robot.wait_idle(30)
        res = run_episode(rig, {"coarse": NaNAfter(policies["coarse"], 4)}, ControlConfig())
        rig.clock.sleep(0.5)
        assert np.allclose(rig.robot.joint_vel_deg_s(), 0.0)
    s = res.summary
    assert s["stop_reason"] == "safety" and s["steps"] == 5 and s["safety_events"] == {"NONFINITE": 1}
    assert not np.any(res.steps[[f"qdot_cmd{i}" for i in range(1, 7)]].iloc[-1])
