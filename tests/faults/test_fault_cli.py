"""Fault rows 'one line, not a traceback', and damaged model files.

Each app stops on our errors with one ``servonet-<app>: <Error>: <message>`` line naming the
file or value at fault, and the error's exit code (``servonet.errors``); ``--debug`` adds the
traceback. Checkpoints and ONNX files that are truncated,
garbage or carry a pickle payload are refused naming the file, and the payload never runs.
"""

from __future__ import annotations

import os
import shutil

import pytest
import torch
from faultlib import assert_one_line_error, run_cli

from conftest import make_tiny_checkpoint
from servonet.deploy.files import ONNX_FILE, POLICY_FILE
from servonet.deploy.policy import Policy
from servonet.errors import ExportError, PolicyError, TrainingError
from servonet.models import load_checkpoint

SENTINEL = "payload_ran"


class _Payload:
    """Unpickling this runs ``touch <dir>/payload_ran``: what a malicious checkpoint does."""

    def __init__(self, folder):
        self.folder = folder

    def __reduce__(self):
        return (os.system, (f"touch {self.folder / SENTINEL}",))


def _payload_checkpoint(tmp_path):
    path = tmp_path / "payload.ckpt"
    torch.save(
        {"state_dict": {}, "hyper_parameters": {"model": {}, "input_hw": [48, 64]}, "x": _Payload(tmp_path)}, path
    )
    return path


def _policy_copy(tiny_policies, tmp_path):
    folder = tmp_path / "policy"
    shutil.copytree(tiny_policies.coarse, folder)
    return folder


@pytest.mark.parametrize("kind", ["garbage", "truncated", "empty", "payload"])
def test_bad_checkpoint_is_refused_naming_the_file(kind, tmp_path):
    if kind == "payload":
        path = _payload_checkpoint(tmp_path)
    else:
        path = tmp_path / f"{kind}.ckpt"
        good = make_tiny_checkpoint(tmp_path / "run" / "checkpoints" / "good.ckpt", 1.0, 0).read_bytes()
        path.write_bytes({"garbage": os.urandom(4096), "truncated": good[: len(good) // 3], "empty": b""}[kind])
    for error in (ExportError, TrainingError):
        with pytest.raises(error, match=f"checkpoint={path}: not a loadable weights-only checkpoint") as info:
            load_checkpoint(path, error)
        assert "weights_only=False" not in str(info.value)  # never advise the unsafe load
    assert not (tmp_path / SENTINEL).exists()


@pytest.mark.slow
@pytest.mark.parametrize("damage", ["truncated", "garbage", "empty"])
def test_damaged_model_onnx_is_a_policy_error_naming_the_file(damage, tiny_policies, tmp_path):
    folder = _policy_copy(tiny_policies, tmp_path)
    onnx = folder / ONNX_FILE
    data = onnx.read_bytes()
    onnx.write_bytes({"truncated": data[: len(data) // 2], "garbage": os.urandom(2048), "empty": b""}[damage])
    with pytest.raises(PolicyError, match=f"{onnx}: not a loadable ONNX graph"):
        Policy.load(folder)


def _servo(*args, tmp_path):
    return run_cli("servo", *args, "record.mlflow=false", f"out={tmp_path / 'run'}", tmp_path=tmp_path)


@pytest.mark.slow
def test_servo_errors_are_one_line(tiny_policies, tmp_path):
    res = _servo(f"policy.coarse={tmp_path / 'nowhere'}", tmp_path=tmp_path)
    assert_one_line_error(res, "PolicyError", f"policy {tmp_path / 'nowhere'}: no such folder")
    folder = _policy_copy(tiny_policies, tmp_path)
    (folder / POLICY_FILE).write_text("{not json")
    res = _servo(f"policy.coarse={folder}", tmp_path=tmp_path)
    assert_one_line_error(res, "PolicyError", f"{folder / POLICY_FILE}: not valid JSON")
    shutil.rmtree(folder)
    folder = _policy_copy(tiny_policies, tmp_path)
    (folder / ONNX_FILE).write_bytes((folder / ONNX_FILE).read_bytes()[:1000])
    res = _servo(f"policy.coarse={folder}", tmp_path=tmp_path)
    assert_one_line_error(res, "PolicyError", f"{folder / ONNX_FILE}: not a loadable ONNX graph")
    assert not (tmp_path / "run").exists()  # refused before the rig opened: nothing moved, nothing written


@pytest.mark.slow
def test_servo_second_client_is_refused_with_one_line(tiny_policies, tmp_path, start_twin):
    from faultlib import TwinSocket

    twin = start_twin()
    with TwinSocket(twin.server.port) as holder:  # another client holds the control port
        holder.wait_for(3000)
        res = _servo(
            f"policy.coarse={tiny_policies.coarse}",
            "robot=meca500",
            f"robot.address={twin.address}",
            "robot.connect_timeout_s=3",
            tmp_path=tmp_path,
        )
    assert_one_line_error(res, "HardwareError", f"cannot connect to the Meca500 at robot.address='{twin.address}'")


@pytest.mark.slow
def test_train_export_evaluate_twin_data_errors_are_one_line(tiny_coarse_dataset, tmp_path, free_port):
    damaged = tmp_path / "damaged"
    shutil.copytree(tiny_coarse_dataset, damaged)
    (damaged / "frames" / "frame_000007.png").unlink()
    res = run_cli("train", f"data.paths=[{damaged}]", f"out_dir={tmp_path / 'train'}", tmp_path=tmp_path)
    assert_one_line_error(res, "DatasetError", f"dataset {damaged} has 1 problem(s)")

    payload = _payload_checkpoint(tmp_path)
    res = run_cli("export", f"checkpoint={payload}", f"out={tmp_path / 'pol'}", tmp_path=tmp_path)
    message = assert_one_line_error(res, "ExportError", f"checkpoint={payload}: not a loadable weights-only")
    assert "GLOBAL" in message and not (tmp_path / SENTINEL).exists()  # refused, never run

    res = run_cli("evaluate", f"policy.coarse={tmp_path / 'nowhere'}", f"out={tmp_path / 'eval'}", tmp_path=tmp_path)
    assert_one_line_error(res, "PolicyError", "no such folder")

    res = run_cli("data", "stats", str(tmp_path / "nowhere"), tmp_path=tmp_path)
    assert_one_line_error(res, "DatasetError", f"dataset {tmp_path / 'nowhere'} has 1 problem(s)")
    assert f"{tmp_path / 'nowhere'}: not a folder" in res.stderr

    port = free_port()
    import socket

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", port))
        busy.listen(1)
        res = run_cli("twin", f"port={port}", "mjpeg_port=null", "duration_s=1", tmp_path=tmp_path)
    assert_one_line_error(res, "ConfigError", f"127.0.0.1:{port} is not free")

    res = run_cli("export", "--debug", f"checkpoint={payload}", f"out={tmp_path / 'pol'}", tmp_path=tmp_path)
    assert res.returncode == ExportError.exit_code and "Traceback" in res.stderr  # the debug flag keeps the traceback
