"""scripts/test.sh and scripts/demo.sh refuse to start a .venv the disk cannot hold, in one line."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("script", ["test.sh", "demo.sh"])
def test_a_disk_too_small_for_the_venv_is_refused_before_anything_is_installed(tmp_path, script):
    (tmp_path / "scripts").mkdir()
    for name in (script, "venv.sh"):
        shutil.copy(REPO / "scripts" / name, tmp_path / "scripts" / name)
    res = subprocess.run(
        ["bash", f"scripts/{script}"],
        cwd=tmp_path,
        env={"PATH": "/usr/bin:/bin", "SERVONET_VENV_MIN_GB": "1000000"},
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 1
    (line,) = res.stderr.strip().splitlines()
    assert line.startswith(f"{script}: ") and "a new .venv needs ~1000000 GB (torch); free some space" in line
    assert not (tmp_path / ".venv").exists()
