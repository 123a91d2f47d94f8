"""Grid-scan collection in the sim: format, labels vs motion, kill -9 and resume, refusals, blanks."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from conftest import TINY_COARSE_OVERRIDES, collect_tiny, compose_app, file_digests
from polling import wait_until
from servonet.config_utils import as_schema
from servonet.data.check import check_dataset, load_dataset
from servonet.data.collect import collect
from servonet.data.format import FRAME_NAME_RE, FRAMES_DIR, HEADER, LABELS_FILE, content_hash, frame_name, read_meta
from servonet.data.grid import arrival_pose
from servonet.data.recorders import resolve_workers
from servonet.data.resume import STAGING_DIR
from servonet.data.writer import STAGE_ROWS_FILE, StageWriter, commit_stage
from servonet.errors import ConfigError, DatasetError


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
        period = meta["grid"]["log_period_s"]
        for k in np.unique(table.ints["trajectory"]):
            t = table.floats["t_s"][table.ints["trajectory"] == k]  # s since the MoveLin was sent
            assert t[0] == pytest.approx(period, abs=1e-9)
            np.testing.assert_allclose(np.diff(t), period, atol=1e-8)  # 9 significant digits in the CSV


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


def _descendants(pid: int) -> list[int]:
    """PIDs of every live process below ``pid`` (from /proc)."""
    parents = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            parents[int(entry.name)] = int(stat.rsplit(")", 1)[1].split()[1])
    found, frontier = [], [pid]
    while frontier:
        kids = [p for p, pp in parents.items() if pp in frontier]
        found += kids
        frontier = kids
    return found


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _start_collection(cfg, tmp_path) -> subprocess.Popen:
    cfg_file = tmp_path / "collect.yaml"
    OmegaConf.save(cfg, cfg_file, resolve=True)
    code = (
        "import sys; from omegaconf import OmegaConf; from servonet.data.collect import collect; "
        "collect(OmegaConf.load(sys.argv[1]))"
    )
    return subprocess.Popen(
        [sys.executable, "-c", code, str(cfg_file)],
        env={**os.environ, "MUJOCO_GL": "egl"},
        stderr=subprocess.PIPE,
        text=True,
    )


def _staged_bytes(staging: Path) -> int:
    """Bytes of staged rows now; a stage committed (moved away) while we look counts 0 (the next poll sees it)."""
    try:
        staged = list(staging.rglob(STAGE_ROWS_FILE)) if staging.exists() else []
    except FileNotFoundError:  # a stage folder moved away during the walk
        return 0
    total = 0
    for rows in staged:
        try:
            total += rows.stat().st_size
        except FileNotFoundError:  # committed by the collection while we looked
            continue
    return total


def _wait_mid_trajectory(child: subprocess.Popen, out: Path) -> None:
    """Returns once trajectory 0 is committed and a later one has > 2 kB of rows in its stage."""

    def mid_trajectory() -> bool:
        assert child.poll() is None, "collection finished before it could be interrupted"
        try:
            done = json.loads((out / "progress.json").read_text())["trajectories_done"]
        except (OSError, ValueError):
            done = 0
        return done >= 1 and _staged_bytes(out / STAGING_DIR) > 2000

    wait_until(mid_trajectory, 120.0, "trajectory 0 committed and a later one staging rows", period_s=0.01)


def _assert_same_as(out: Path, reference: Path) -> None:
    """Same frames, rows per cell, labels (1e-6) and PNG bytes (CRC) as the reference dataset."""
    assert check_dataset(out, decode=True) == []
    assert not (out / STAGING_DIR).exists()
    names = sorted(p.name for p in (out / FRAMES_DIR).iterdir())
    _, table = load_dataset(out)
    _, ref = load_dataset(reference)
    assert names == sorted(table.names) == [frame_name(i) for i in range(len(table))]  # no orphan/tmp, no gap
    assert len(set(table.names)) == len(table)  # no duplicate row
    for key in ("trajectory", "cell_row", "cell_col"):
        np.testing.assert_array_equal(table.ints[key], ref.ints[key])
    np.testing.assert_allclose(table.labels, ref.labels, atol=1e-6)
    np.testing.assert_allclose(table.floats["t_s"], ref.floats["t_s"], atol=1e-9)
    np.testing.assert_array_equal(table.ints["png_crc32"], ref.ints["png_crc32"])  # same images


def test_kill_9_mid_collection_then_resume(tiny_coarse_dataset, tmp_path):
    out = tmp_path / "ds"
    cfg = compose_app("collect", [*TINY_COARSE_OVERRIDES, f"out={out}"])  # two recording processes
    child = _start_collection(cfg, tmp_path)
    try:
        _wait_mid_trajectory(child, out)
        workers = _descendants(child.pid)
    finally:
        os.kill(child.pid, signal.SIGKILL)
        child.wait()
    assert child.returncode == -signal.SIGKILL
    assert len(workers) >= 2  # the recorders (and multiprocessing's resource tracker)
    wait_until(lambda: not any(_alive(p) for p in workers), 10.0, "the recording processes to end with the collection")
    assert any("collection incomplete" in p.message for p in check_dataset(out, decode=False))
    (out / FRAMES_DIR / f".{frame_name(999)}.tmp").write_bytes(b"half a png")  # a crash inside a PNG write
    collect(cfg)  # same configuration: resumes, redoing the interrupted trajectories
    _assert_same_as(out, tiny_coarse_dataset)


def test_serial_collection_equals_parallel(tiny_coarse_dataset, tmp_path):
    out = collect_tiny(tmp_path / "serial", [*TINY_COARSE_OVERRIDES, "workers=1"])
    _assert_same_as(out, tiny_coarse_dataset)


def test_a_dead_worker_stops_the_collection_and_resume_completes_it(tiny_coarse_dataset, tmp_path):
    out = tmp_path / "ds"
    cfg = compose_app("collect", [*TINY_COARSE_OVERRIDES, f"out={out}"])
    child = _start_collection(cfg, tmp_path)
    try:
        _wait_mid_trajectory(child, out)
        recorders = [
            p for p in _descendants(child.pid) if b"resource_tracker" not in Path(f"/proc/{p}/cmdline").read_bytes()
        ]
        os.kill(recorders[0], signal.SIGKILL)  # a recording process crashes
        _, stderr = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert child.returncode == 1
    assert "died (exit code -9)" in stderr
    done = json.loads((out / "progress.json").read_text())["trajectories_done"]
    assert 1 <= done < 4
    collect(cfg)
    _assert_same_as(out, tiny_coarse_dataset)


def test_a_failing_trajectory_is_reported_and_the_folder_resumes(tiny_coarse_dataset, tmp_path):
    out = tmp_path / "ds"
    with pytest.raises(
        DatasetError,
        match=r"collection worker servonet-collect-\d failed in trajectory \d: "
        r".*0\.05",
    ):
        collect_tiny(out, [*TINY_COARSE_OVERRIDES, "move_timeout_s=0.05"])  # MovePose cannot finish in 50 ms
    assert read_meta(out)["complete"] is False
    assert not (out / "progress.json").exists() and not list((out / FRAMES_DIR).glob("*.png"))  # nothing committed
    collect_tiny(out, TINY_COARSE_OVERRIDES)  # the timeout is operational: same dataset, resumed
    _assert_same_as(out, tiny_coarse_dataset)


@pytest.mark.slow  # starts collection worker processes
def test_a_worker_that_cannot_open_its_rig_is_reported_before_anything_is_written(tmp_path):
    out = tmp_path / "never"
    with pytest.raises(
        DatasetError,
        match=r"servonet-collect-\d failed while opening the rig: ConfigError: "
        r".*pip_segments",
    ):
        collect_tiny(out, [*TINY_COARSE_OVERRIDES, "world.die.pip_segments=2"])  # checked when the world is built
    assert not out.exists()


@pytest.mark.slow  # composes six collect configs
def test_worker_count_resolution_and_refusals(tmp_path):
    sim = compose_app("collect", ["workers=null"])
    assert resolve_workers(sim, 52) == len(os.sched_getaffinity(0))
    assert resolve_workers(sim, 1) == 1
    assert resolve_workers(compose_app("collect", ["workers=3"]), 52) == 3
    real = compose_app("collect", ["robot=meca500", "camera=usb"])
    assert resolve_workers(real, 52) == 1
    with pytest.raises(ConfigError, match="workers=2 needs a simulated rig"):
        resolve_workers(compose_app("collect", ["robot=meca500", "camera=usb", "workers=2"]), 52)
    with pytest.raises(ConfigError, match="workers=0"):
        resolve_workers(compose_app("collect", ["workers=0"]), 52)
    with pytest.raises(ConfigError, match="png_filter='fastest'"):
        collect(compose_app("collect", ["png_filter=fastest", f"out={tmp_path / 'never'}"]))
    assert not (tmp_path / "never").exists()


def test_commit_stage_moves_frames_and_refuses_a_broken_stage(tmp_path):
    values = {c: 0.5 for c in HEADER[1:] if c != "png_crc32"} | {
        "trajectory": 3,
        "cell_row": 1,
        "cell_col": 2,
        "blank": 0,
    }
    image = np.full((48, 64, 3), 90, np.uint8)
    for name, broken in (("ok", False), ("broken", True)):
        stage, dataset = tmp_path / name / "stage", tmp_path / name / "dataset"
        with StageWriter(stage, 1, "none", 4) as writer:
            for _ in range(3):
                writer.put(image, values)
        if broken:
            (stage / frame_name(1)).unlink()  # a PNG lost from the stage
            with pytest.raises(DatasetError, match=r"3 rows and 2 PNGs"):
                commit_stage(stage, dataset, 10, fsync=False)
            assert not (dataset / LABELS_FILE).exists()
            continue
        assert commit_stage(stage, dataset, 10, fsync=False) == 3
        lines = (dataset / LABELS_FILE).read_text().splitlines()
        assert lines[0].split(",") == HEADER
        assert [ln.split(",")[0] for ln in lines[1:]] == [frame_name(i) for i in (10, 11, 12)]
        assert sorted(p.name for p in (dataset / FRAMES_DIR).iterdir()) == [frame_name(i) for i in (10, 11, 12)]
        assert not list(stage.glob("*.png"))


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


_VARIED = [
    f"world.randomize.{f}.enabled=true" for f in ("die", "light", "table", "camera", "latency", "mount", "clutter")
]


@pytest.mark.slow  # a real (1-cell) collection
def test_blank_trajectories_yaw_jitter_and_world_variation(tmp_path):
    out = collect_tiny(
        tmp_path / "blank",
        [
            "grid=refine",
            "grid.rows=1",
            "grid.cols=1",
            "grid.speed_mm_s=40",
            "blank_fraction=1.0",
            "die_yaw_jitter_deg=20",
            "world.randomize.light.enabled=true",
            "world.randomize.die.enabled=true",
            "progress=false",
            "fsync=false",
        ],
    )
    meta, table = load_dataset(out, decode=True)
    assert [t["blank"] for t in meta["trajectories"]] == [False, True]
    yaws = [t["die_yaw_deg"] for t in meta["trajectories"]]
    assert all(abs(y) <= 20 for y in yaws) and yaws[0] != yaws[1]
    assert meta["variation_factors"] == ["die", "light"]
    from servonet.sim.variation import draw_variation
    from servonet.sim.variation_config import RandomizeConfig

    randomize = as_schema(meta["config"]["world"]["randomize"], RandomizeConfig)
    for traj, drawn in zip(meta["trajectories"], meta["world_variation"], strict=True):
        replay = draw_variation(randomize, traj["world_seed"]).as_dict()  # each trajectory's world, from its seed
        assert json.loads(json.dumps(replay)) == drawn and drawn["camera"] is None
    gains = [r["light"]["intensity"] for r in meta["world_variation"]]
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
def test_serial_collection_equals_parallel_in_a_varied_world(tmp_path):
    """Every factor on, sensor noise and latency included: serial and parallel write the same bytes.

    Each trajectory's world and noise come from its own seed, so two recording processes write
    the same PNG bytes as one.
    """
    overrides = [*TINY_COARSE_OVERRIDES, *_VARIED, "grid.speed_mm_s=200"]
    parallel = collect_tiny(tmp_path / "parallel", overrides)
    serial = collect_tiny(tmp_path / "serial", [*overrides, "workers=1"])
    _assert_same_as(serial, parallel)
    meta = read_meta(serial)
    assert meta["variation_factors"] == ["die", "light", "table", "camera", "latency", "mount", "clutter"]
    assert meta["world_variation"] == read_meta(parallel)["world_variation"]
    assert len({json.dumps(v) for v in meta["world_variation"]}) == 4


@pytest.mark.slow
def test_acceptance_commands(tmp_path):
    out = tmp_path / "accept"
    env = {**os.environ, "MUJOCO_GL": "egl"}
    bin_dir = Path(sys.executable).parent
    run = subprocess.run(
        [
            bin_dir / "servonet-collect",
            "grid=coarse",
            "grid.rows=2",
            "grid.cols=2",
            "grid.speed_mm_s=60",
            f"out={out}",
            "progress=false",
            f"hydra.run.dir={tmp_path / 'h1'}",
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    check = subprocess.run(
        [bin_dir / "servonet-data", "check", str(out), f"hydra.run.dir={tmp_path / 'h2'}"],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert check.returncode == 0, check.stdout[-2000:] + check.stderr[-2000:]
    assert "OK" in check.stdout
    assert all(FRAME_NAME_RE.match(p.name) for p in (out / FRAMES_DIR).iterdir())
