"""Fault rows of dataset collection.

Two collections into one folder, a finished dataset that lost a frame, and a full disk
mid-collection. Nothing committed is lost or overwritten; the one who must
stop says why in one line; a resumed collection ends identical to an undisturbed one.
"""

from __future__ import annotations

import errno
import json
import shutil
import subprocess

import pytest
from faultlib import assert_one_line_error, cli, run_cli

from conftest import TINY_COARSE_OVERRIDES, compose_app, file_digests
from servonet.data import writer
from servonet.data.check import check_dataset
from servonet.data.collect import collect
from servonet.errors import DatasetError
from test_data_collect import _assert_same_as

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]

SERIAL = [*TINY_COARSE_OVERRIDES, "workers=1"]  # serial equals parallel (test_data_collect)


def test_a_second_collection_into_the_same_folder_is_refused(tiny_coarse_dataset, tmp_path):
    """Two identical commands started together: one collects, the other is refused by the folder lock."""
    out = tmp_path / "ds"
    procs = [cli("collect", *SERIAL, f"out={out}", tmp_path=tmp_path / str(i)) for i in range(2)]
    try:
        outputs = [p.communicate(timeout=240) for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
    results = sorted(
        (subprocess.CompletedProcess(p.args, p.returncode, *o) for p, o in zip(procs, outputs, strict=True)),
        key=lambda r: r.returncode,
    )
    assert [r.returncode for r in results] == [0, DatasetError.exit_code], [r.stderr[-2000:] for r in results]
    assert_one_line_error(results[1], "DatasetError", f"out={out} is being written by another servonet-collect")
    _assert_same_as(out, tiny_coarse_dataset)  # the winner was not disturbed


def test_a_finished_dataset_missing_a_frame_is_not_reported_complete(tiny_coarse_dataset, tmp_path):
    out = tmp_path / "ds"
    shutil.copytree(tiny_coarse_dataset, out)
    (out / "frames" / "frame_000042.png").unlink()
    before = file_digests(out)
    res = run_cli("collect", *TINY_COARSE_OVERRIDES, f"out={out}", tmp_path=tmp_path)
    message = assert_one_line_error(res, "DatasetError", f"out={out} is marked complete but 1 problem(s)")
    assert "frame_000042.png" in message and "missing image" in message
    assert file_digests(out) == before  # nothing touched


def test_a_full_disk_mid_collection_stops_cleanly_and_resumes_to_the_same_dataset(
    tiny_coarse_dataset, tmp_path, monkeypatch
):
    out = tmp_path / "ds"
    cfg = compose_app("collect", [*SERIAL, f"out={out}"])
    writes = []

    def full_disk_open(path, mode="r", *args, **kwargs):
        if "w" in mode and str(path).endswith(".tmp") and (out / "progress.json").exists():
            writes.append(path)
            if len(writes) > 10:  # the disk fills 10 frames into trajectory 1
                raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return open(path, mode, *args, **kwargs)

    monkeypatch.setattr(writer, "open", full_disk_open, raising=False)
    with pytest.raises(DatasetError, match="No space left on device"):
        collect(cfg)
    monkeypatch.undo()  # space freed
    problems = check_dataset(out, decode=False)
    assert [p.message for p in problems if "collection incomplete" not in p.message] == []  # committed part intact
    assert json.loads((out / "progress.json").read_text())["trajectories_done"] == 1
    collect(cfg)  # the same command resumes
    _assert_same_as(out, tiny_coarse_dataset)
