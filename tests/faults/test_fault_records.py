"""Fault rows of ``servonet-servo``'s run record.

Ctrl-C, a dead camera stream, any exception, a time or
step limit and an ``out=`` that already holds a record. Each ends with the arm stopped (the zero
command is the last recorded row), no joint speed past Table 3.1 in the table, the record on disk and
one clear line with its exit code.
"""

from __future__ import annotations

import json
import signal
import subprocess
import time

import imageio.v2 as imageio
import pytest
from faultlib import assert_one_line_error, assert_record_safe, cli, servo_overrides

from conftest import compose_app, file_digests
from servonet.errors import ConfigError, HardwareError

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]


def _servo_cfg(tiny_policies, out, *overrides):
    return compose_app(
        "servo",
        [
            *servo_overrides(tiny_policies, out),
            "record.plots=false",
            *overrides,
        ],
    )


def _video_frames(path):
    with imageio.get_reader(path) as reader:  # an mp4 left unfinished has no index and does not open
        return reader.count_frames()


def test_sigint_mid_run_records_everything_and_exits_130(tiny_policies, tmp_path):
    out = tmp_path / "run"
    proc = cli(
        "servo",
        f"policy.coarse={tiny_policies.coarse}",
        f"policy.refine={tiny_policies.refine}",
        "record.mlflow=false",
        f"out={out}",
        tmp_path=tmp_path,
    )
    deadline = time.monotonic() + 120
    while not (out / "endoscope.mp4").exists():  # the loop is ticking
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.05)
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    res = subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr)
    assert_one_line_error(res, "InterruptedRunError", f"the arm was stopped, record in {out}")
    assert res.returncode == 130
    steps = assert_record_safe(out, "interrupted")
    assert steps["branch"].iloc[-1] == "stop" and len(steps) >= 3
    assert json.loads((out / "summary.json").read_text())["error"].startswith("KeyboardInterrupt")
    ticks = len(steps) - 1  # every tick's frame, but the interrupt may land before the last tick's scene render
    assert _video_frames(out / "endoscope.mp4") == ticks and ticks - 1 <= _video_frames(out / "scene.mp4") <= ticks
    assert (out / "config.yaml").is_file() and (out / "plots" / "tcp_path.png").is_file()
    lines = stdout.strip().splitlines()
    (summary_line,) = [line for line in lines if line.startswith("interrupted: ")]
    assert summary_line.startswith("interrupted: reached=False") and summary_line.endswith(f"record in {out}")
    assert lines[-1].strip() == "stopped early (KeyboardInterrupt): not reached"  # the verdict last


def test_dead_camera_stream_mid_run_is_recorded_then_raised(tiny_policies, tmp_path, monkeypatch):
    from servonet.apps.servo import servo
    from servonet.sim.camera import SimCamera

    read, reads = SimCamera.read, []

    def dying_read(self):
        reads.append(1)
        if len(reads) > 15:
            raise HardwareError("camera stream lost: no frame for 2.0 s (fault injected)")
        return read(self)

    monkeypatch.setattr(SimCamera, "read", dying_read)
    out = tmp_path / "run"
    with pytest.raises(HardwareError, match="camera stream lost"):
        servo(_servo_cfg(tiny_policies, out))
    steps = assert_record_safe(out, "error")
    assert len(steps) == 16 and steps["branch"].iloc[-1] == "stop"  # 15 ticks, then the stop that was sent
    summary = json.loads((out / "summary.json").read_text())
    assert summary["error"] == "HardwareError: camera stream lost: no frame for 2.0 s (fault injected)"
    assert _video_frames(out / "endoscope.mp4") == 15


def test_any_exception_in_the_loop_is_recorded_then_raised(tiny_policies, tmp_path, monkeypatch):
    from servonet.apps.servo import servo
    from servonet.deploy.policy import Policy

    predict, calls = Policy.predict, []

    def failing_predict(self, image):
        calls.append(1)
        if len(calls) > 6:
            raise RuntimeError("a bug in the network runtime (fault injected)")
        return predict(self, image)

    monkeypatch.setattr(Policy, "predict", failing_predict)
    out = tmp_path / "run"
    with pytest.raises(RuntimeError, match="fault injected"):
        servo(_servo_cfg(tiny_policies, out))
    steps = assert_record_safe(out, "error")
    assert len(steps) == 7
    assert json.loads((out / "summary.json").read_text())["error"].startswith("RuntimeError: a bug")


@pytest.mark.parametrize(
    ("override", "stop_reason"), [("control.max_steps=8", "max_steps"), ("control.max_duration_s=0.3", "time_limit")]
)
def test_a_limit_ends_the_record_on_the_zero_command(tiny_policies, tmp_path, override, stop_reason):
    from servonet.apps.servo import servo

    out = tmp_path / "run"
    result = servo(_servo_cfg(tiny_policies, out, override))
    steps = assert_record_safe(out, stop_reason)
    assert steps["branch"].iloc[-1] == "stop" and steps["branch"].iloc[-2] == "cnn"
    assert result.steps["qdot_cmd3"].iloc[-2] != 0.0  # the last tick was still moving: the stop row is needed


def test_out_holding_a_record_is_refused_and_left_untouched(tiny_policies, tmp_path):
    from servonet.apps.servo import servo

    out = tmp_path / "run"
    servo(_servo_cfg(tiny_policies, out, "control.max_steps=3"))
    before = file_digests(out)
    with pytest.raises(ConfigError, match="never overwritten"):
        servo(_servo_cfg(tiny_policies, out, "control.max_steps=5"))
    assert file_digests(out) == before


def test_evaluate_out_holding_a_report_is_refused_before_anything_runs(tmp_path, monkeypatch):
    """``servonet-evaluate out=`` an earlier report: it was overwritten (episodes.csv, report.json) without a word."""
    from servonet.evaluation import evaluate
    from servonet.evaluation.plan import EpisodePlan

    monkeypatch.setattr(EpisodePlan, "load_policies", lambda self: pytest.fail("policies loaded"))
    out = tmp_path / "eval"
    out.mkdir()
    (out / "report.json").write_text('{"success_rate": 0.98}')
    (out / "episodes.csv").write_text("scenario,baseline,success\nnominal,IBVS,True\n")
    before = file_digests(out)
    cfg = compose_app("evaluate", ["baseline=ibvs", "episodes=1", "progress=false", "mlflow.enabled=false"])
    cfg.out = str(out)
    with pytest.raises(ConfigError, match=r"already holds episodes.csv, report.json: an evaluation report is never"):
        evaluate(cfg)
    assert file_digests(out) == before
    cfg.out = str(tmp_path / "hardware")  # a refusal of the settings comes first and writes nothing either
    cfg.robot = compose_app("evaluate", ["robot=meca500"]).robot
    cfg.workers = 2
    with pytest.raises(ConfigError, match=r"workers=2 needs a simulated rig"):
        evaluate(cfg)
    assert not (tmp_path / "hardware").exists()
