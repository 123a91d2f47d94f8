"""Grid-scan collection in the sim: format, labels vs motion, kill -9 and resume, refusals, blanks."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import TINY_COARSE_OVERRIDES, collect_tiny, compose_app, file_digests
from omegaconf import OmegaConf

from servonet.data.check import check_dataset, load_dataset
from servonet.data.collect import collect
from servonet.data.format import FRAME_NAME_RE, FRAMES_DIR, HEADER, LABELS_FILE, content_hash, frame_name, read_meta
from servonet.data.grid import arrival_pose
from servonet.errors import DatasetError


def test_tiny_datasets_have_the_contract_format(tiny_coarse_dataset, tiny_refine_dataset):
    for d, kind, z0 in ((tiny_coarse_dataset, "coarse", 190.0), (tiny_refine_dataset, "refine", 40.0)):
        header = (d / LABELS_FILE).read_text().splitlines()[0].split(",")
        assert header[:7] == ["image_filename"] + [f"v_task_{i}" for i in range(1, 7)]
        assert header == HEADER
        meta = read_meta(d)
        assert meta["kind"] == kind and meta["complete"] is True
        assert meta["image_hw"] == [480, 640] and meta["camera"]["intrinsics"]["fx"] > 0
        assert meta["content_hash"] == content_hash(d) and meta["software_version"]
        assert meta["grid"]["base_pose"][2] == z0
        assert len(meta["trajectories"]) == 4
        assert {(t["cell_row"], t["cell_col"]) for t in meta["trajectories"]} == {(0, 0), (1, 0), (0, 1), (1, 1)}
        _, table = load_dataset(d, decode=True)
        assert sum(meta["trajectory_frames"]) == len(table) == meta["n_frames"]
        assert [n for n in table.names] == [frame_name(i) for i in range(len(table))]
        assert min(meta["trajectory_frames"]) >= 20
        lin = np.linalg.norm(table.labels[:, :3], axis=1)
        np.testing.assert_allclose(lin, 1.0, atol=1e-6)  # moving on every logged frame
        assert np.all(table.labels[:, 3:] == 0)  # orientation fixed: |w| < eta2


def test_labels_agree_with_tcp_motion(tiny_coarse_dataset):
    meta, table = load_dataset(tiny_coarse_dataset)
    grid = OmegaConf.create(meta["grid"])
    pos = np.stack([table.floats[c] for c in ("tcp_x", "tcp_y", "tcp_z")], axis=1)
    speed = np.linalg.norm(np.stack([table.floats[c] for c in ("vx_mm_s", "vy_mm_s", "vz_mm_s")], 1), axis=1)
    checked = 0
    for k in np.unique(table.ints["trajectory"]):
        idx = np.flatnonzero(table.ints["trajectory"] == k)
        step = np.diff(pos[idx], axis=0)
        direction = step / np.linalg.norm(step, axis=1, keepdims=True)
        label = table.labels[idx[1:], :3]
        cruise = speed[idx[1:]] > 0.5 * grid.speed_mm_s  # away from the ramps
        cos = np.sum(direction * label, axis=1)
        assert cruise.sum() >= 10 and np.all(cos[cruise] > 0.99), cos[cruise].min()
        # and the label points from the base pose to the cell's arrival pose
        r, c = table.ints["cell_row"][idx[0]], table.ints["cell_col"][idx[0]]
        line = arrival_pose(grid, r, c)[:3] - np.asarray(meta["grid"]["base_pose"][:3])
        err = np.linalg.norm(label[cruise] - line / np.linalg.norm(line), axis=1)
        assert err.max() < 2.5e-3, err.max()  # 1.4e-3 at 120 mm/s with the sim's 2 ms substep
        assert np.linalg.norm(pos[idx[-1]] - arrival_pose(grid, r, c)[:3]) < 3.0
        checked += int(cruise.sum())
    assert checked > 100


def test_kill_9_mid_collection_then_resume(tiny_coarse_dataset, tmp_path):
    out = tmp_path / "ds"
    cfg = compose_app("collect", [*TINY_COARSE_OVERRIDES, f"out={out}"])
    cfg_file = tmp_path / "collect.yaml"
    OmegaConf.save(cfg, cfg_file, resolve=True)
    code = "import sys; from omegaconf import OmegaConf; from servonet.data.collect import collect; " \
           "collect(OmegaConf.load(sys.argv[1]))"
    child = subprocess.Popen([sys.executable, "-c", code, str(cfg_file)], env={**os.environ, "MUJOCO_GL": "egl"})
    deadline = time.monotonic() + 120
    try:
        while True:  # kill once trajectory 0 is finished and trajectory 1 has rows on disk
            assert child.poll() is None, "collection finished before it could be killed"
            assert time.monotonic() < deadline, "collection made no progress"
            try:
                progress = json.loads((out / "progress.json").read_text())
            except (OSError, ValueError):
                progress = {"trajectories_done": 0}
            if progress["trajectories_done"] == 1 and (out / LABELS_FILE).stat().st_size > progress["labels_bytes"] + 2000:
                break
            time.sleep(0.01)
    finally:
        os.kill(child.pid, signal.SIGKILL)
        child.wait()
    assert child.returncode == -signal.SIGKILL
    assert any("collection incomplete" in p.message for p in check_dataset(out, decode=False))
    (out / FRAMES_DIR / f".{frame_name(999)}.tmp").write_bytes(b"half a png")  # a crash inside a PNG write
    collect(cfg)  # same configuration: resumes, redoing trajectory 1
    assert check_dataset(out, decode=True) == []
    names = sorted(p.name for p in (out / FRAMES_DIR).iterdir())
    _, table = load_dataset(out)
    _, ref = load_dataset(tiny_coarse_dataset)
    assert names == sorted(table.names) == [frame_name(i) for i in range(len(table))]  # no orphan/tmp, no gap
    assert len(set(table.names)) == len(table)  # no duplicate row
    for key in ("trajectory", "cell_row", "cell_col"):
        np.testing.assert_array_equal(table.ints[key], ref.ints[key])  # same rows per cell as uninterrupted
    np.testing.assert_allclose(table.labels, ref.labels, atol=1e-6)
    np.testing.assert_array_equal(table.ints["png_crc32"], ref.ints["png_crc32"])  # same images


def test_foreign_folders_are_refused_untouched(tiny_coarse_dataset, tmp_path):
    before = file_digests(tiny_coarse_dataset)
    with pytest.raises(DatasetError, match=r"another configuration.*grid\.rows: 2 -> 3"):
        collect_tiny(tiny_coarse_dataset, [*TINY_COARSE_OVERRIDES, "grid.rows=3"])
    assert file_digests(tiny_coarse_dataset) == before
    collect_tiny(tiny_coarse_dataset, TINY_COARSE_OVERRIDES)  # same config, complete: nothing to do
    assert file_digests(tiny_coarse_dataset) == before
    other = tmp_path / "not_a_dataset"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(DatasetError, match="not a servonet dataset"):
        collect_tiny(other, TINY_COARSE_OVERRIDES)
    assert [p.name for p in other.iterdir()] == ["notes.txt"]


def test_blank_trajectories_yaw_jitter_and_world_randomization(tmp_path):
    out = collect_tiny(tmp_path / "blank", ["grid=refine", "grid.rows=1", "grid.cols=1", "grid.speed_mm_s=40",
                                            "blank_fraction=1.0", "die_yaw_jitter_deg=20", "randomize_world=true",
                                            "progress=false", "fsync_rows=false"])
    meta, table = load_dataset(out, decode=True)
    assert [t["blank"] for t in meta["trajectories"]] == [False, True]
    yaws = [t["die_yaw_deg"] for t in meta["trajectories"]]
    assert all(abs(y) <= 20 for y in yaws) and yaws[0] != yaws[1]
    gains = [r["light_gain"][0] for r in meta["world_randomization"]]
    assert len(gains) == 2 and gains[0] != gains[1]
    blank = table.ints["blank"] == 1
    assert blank.any() and (~blank).any()
    assert np.all(table.labels[blank] == 0) and np.all(np.linalg.norm(table.labels[~blank, :3], axis=1) > 0.999)
    # same motion, so the raw velocity matches; only the die (and the label) differ
    last = [np.flatnonzero(m)[-1] for m in (~blank, blank)]
    from servonet.data.image import decode_png

    die, empty = (decode_png((out / FRAMES_DIR / table.names[i]).read_bytes(), "x").astype(float) for i in last)
    assert np.abs(die - empty).mean() > 5.0


@pytest.mark.slow
def test_acceptance_commands(tmp_path):
    out = tmp_path / "accept"
    env = {**os.environ, "MUJOCO_GL": "egl"}
    bin_dir = Path(sys.executable).parent
    run = subprocess.run([bin_dir / "servonet-collect", "grid=coarse", "grid.rows=2", "grid.cols=2",
                          "grid.speed_mm_s=60", f"out={out}", "progress=false", f"hydra.run.dir={tmp_path / 'h1'}"],
                         env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    check = subprocess.run([bin_dir / "servonet-data", "check", str(out), f"hydra.run.dir={tmp_path / 'h2'}"],
                           env=env, capture_output=True, text=True, timeout=300)
    assert check.returncode == 0, check.stdout[-2000:] + check.stderr[-2000:]
    assert "OK" in check.stdout
    assert all(FRAME_NAME_RE.match(p.name) for p in (out / FRAMES_DIR).iterdir())
