"""Schemas and the data tools import none of the implementations: no vendor SDK, no MuJoCo, no torch.

Each case runs in a fresh interpreter and reads its ``sys.modules`` afterwards; a
missing SDK is simulated by a ``None`` entry in ``sys.modules`` (what Python does
for a module that cannot be imported).
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
HEAVY = ("mecademicpy", "bota_driver", "mujoco", "torch", "lightning", "mlflow", "onnxruntime", "matplotlib")


def _run(code: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], cwd=cwd, capture_output=True, text=True, timeout=120
    )


def _data_tool_modules(folder: Path, cwd: Path) -> tuple[int, str, list[str]]:
    """Runs ``servonet-data check FOLDER``; returns (exit code, stdout, heavy modules it loaded)."""
    run = _run(
        f"""
        import json, sys
        from servonet.cli import data
        sys.argv = ["servonet-data", "check", {str(folder)!r}]
        try:
            data.main()
            code = 0
        except SystemExit as exc:
            code = exc.code
        print(json.dumps({{"code": code, "heavy": [m for m in {HEAVY!r} if m in sys.modules]}}))
        """,
        cwd,
    )
    assert run.returncode == 0, run.stderr
    *out, last = run.stdout.strip().splitlines()
    result = json.loads(last)
    return result["code"], "\n".join(out), result["heavy"]


def test_registering_every_schema_imports_no_implementation(tmp_path):
    run = _run(
        f"""
        import sys
        from servonet.schemas import register_all
        register_all()
        print([m for m in {HEAVY!r} + ("cv2", "pandas") if m in sys.modules])
        """,
        tmp_path,
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "[]"


def test_data_check_of_a_bad_folder_imports_no_sdk_nor_mujoco(tmp_path):
    code, out, heavy = _data_tool_modules(tmp_path / "missing", tmp_path)
    assert code == 1 and "not a folder" in out
    assert heavy == []


@pytest.mark.slow
def test_data_check_of_a_dataset_imports_no_sdk_nor_mujoco(tiny_coarse_dataset, tmp_path):
    code, out, heavy = _data_tool_modules(tiny_coarse_dataset, tmp_path)
    assert code == 0 and ": OK (" in out
    assert heavy == []


@pytest.mark.slow  # a fresh interpreter per case
@pytest.mark.parametrize(
    ("sdk", "overrides", "distribution"),
    [
        ("mecademicpy", ["robot=meca500", "robot.address=127.0.0.1:1"], "mecademicpy"),
        ("bota_driver", ["force_sensor=bota"], "bota-driver"),
    ],
)
def test_a_missing_sdk_is_a_hardware_error_naming_the_extra(tmp_path, sdk, overrides, distribution):
    run = _run(
        f"""
        import sys
        sys.modules[{sdk!r}] = None  # as if not installed
        sys.path.insert(0, {str(TESTS)!r})
        from conftest import compose_app
        from servonet.errors import HardwareError
        from servonet.rig import open_rig
        cfg = compose_app("servo", ["policy.coarse=x", *{overrides!r}])
        try:
            with open_rig(cfg):
                pass
        except HardwareError as exc:
            print("HardwareError:", exc)
        """,
        tmp_path,
    )
    assert run.returncode == 0, run.stderr
    assert f"{overrides[0]} needs {distribution}, which is not installed" in run.stdout
    assert "pip install 'servonet[hardware]'" in run.stdout
