"""The presence gate measured at export (servonet.deploy.presence): formula, filters, wiring."""

from __future__ import annotations

import json
import zlib

import numpy as np
import pytest

from conftest import TINY_COARSE_OVERRIDES, collect_tiny, make_tiny_checkpoint
from servonet.data import decode_png, load_dataset
from servonet.deploy import Policy, export_policy
from servonet.deploy.config import PresenceConfig
from servonet.deploy.presence import measure_presence
from servonet.errors import ExportError

pytestmark = pytest.mark.slow  # a collection with blank trajectories


@pytest.fixture(scope="module")
def blank_dataset(tmp_path_factory):
    """1 x 2 coarse cells plus one blank trajectory (blank_fraction 0.5)."""
    overrides = [o for o in TINY_COARSE_OVERRIDES if not o.startswith("grid.rows")]
    return collect_tiny(tmp_path_factory.mktemp("blank") / "dataset", [*overrides, "grid.rows=1", "blank_fraction=0.5"])


def _oracle(dataset, blank_range, die_range, low_die_below_z_mm):
    """A norm per frame, keyed by its pixels: blanks and die frames drawn from known ranges.

    Die frames with the TCP below ``low_die_below_z_mm`` get 0.01 (the refine range: must be ignored).
    """
    _, table = load_dataset(dataset)
    rng = np.random.default_rng(1)
    norms, blank, die = {}, [], []
    for name, b, z in zip(table.names, table.ints["blank"], table.floats["tcp_z"], strict=True):
        img = decode_png((dataset / "frames" / name).read_bytes(), name)
        key = zlib.crc32(img.tobytes())
        if b:
            norms[key] = rng.uniform(*blank_range)
            blank.append(norms[key])
        elif z <= low_die_below_z_mm:
            norms[key] = 0.01
        else:
            norms[key] = rng.uniform(*die_range)
            die.append(norms[key])
    return (lambda image: norms[zlib.crc32(np.ascontiguousarray(image).tobytes())]), np.array(blank), np.array(die)


def test_the_gate_lies_halfway_between_the_blank_max_and_the_die_quantile(blank_dataset):
    predict_norm, blank, die = _oracle(blank_dataset, (0.0, 0.35), (0.55, 1.0), 40.0)
    assert len(blank) > 5 and len(die) > 20
    gate = measure_presence(predict_norm, [blank_dataset], 10_000, 40.0, 0.05)
    assert (gate.n_blank, gate.n_die) == (len(blank), len(die))
    assert gate.blank_max == pytest.approx(blank.max())
    assert gate.die_q == pytest.approx(np.quantile(die, 0.05))
    assert gate.threshold == pytest.approx((blank.max() + np.quantile(die, 0.05)) / 2)
    # Counting the frames below the hand-over height (norm 0.01) would put die_q under the blanks.
    low = measure_presence(predict_norm, [blank_dataset], 10_000, -np.inf, 0.05)
    assert low.die_q == pytest.approx(0.01) and low.threshold is None


def test_overlapping_norms_store_no_gate(blank_dataset):
    predict_norm, _, _ = _oracle(blank_dataset, (0.0, 0.7), (0.5, 1.0), 40.0)
    gate = measure_presence(predict_norm, [blank_dataset], 10_000, 40.0, 0.05)
    assert gate.blank_max > gate.die_q and gate.threshold is None


def test_a_dataset_without_blanks_measures_nothing(tiny_coarse_dataset):
    gate = measure_presence(lambda image: 1.0, [tiny_coarse_dataset], 50, 40.0, 0.01)
    assert (gate.threshold, gate.blank_max, gate.n_blank, gate.n_die) == (None, None, 0, 0)


def test_no_die_frame_above_the_height_is_refused(blank_dataset):
    with pytest.raises(ExportError, match="no die frame above z = 500"):
        measure_presence(lambda image: 1.0, [blank_dataset], 50, 500.0, 0.01)


def test_export_writes_the_gate_and_the_policy_carries_it(tmp_path, blank_dataset):
    ckpt = make_tiny_checkpoint(tmp_path / "train" / "checkpoints" / "best.ckpt", 1.0, 0)
    cfg = PresenceConfig(frames=20, die_above_z_mm=40.0, die_quantile=0.05)
    meta = export_policy(ckpt, tmp_path / "p", role="coarse", dataset=blank_dataset, frames=4, presence=cfg)
    stored = json.loads((tmp_path / "p" / "policy.json").read_text())["presence"]
    assert stored == meta["presence"] and stored["n_blank"] == 20 and stored["n_die"] == 20
    policy = Policy.load(tmp_path / "p")
    assert policy.presence_threshold == stored["threshold"]
    # The tiny net answers blanks and dice alike: the gate is stored exactly when the two separate.
    assert (stored["threshold"] is None) == (stored["blank_max"] >= stored["die_q"])
    # The oracle: the policy's own norms on the frames the export drew (re-measured independently).
    again = measure_presence(lambda im: float(np.linalg.norm(policy.predict(im)[:3])), [blank_dataset], 20, 40.0, 0.05)
    assert again.blank_max == pytest.approx(stored["blank_max"], abs=1e-6)
    assert again.die_q == pytest.approx(stored["die_q"], abs=1e-6)
    frame = decode_png(next((blank_dataset / "frames").glob("*.png")).read_bytes(), "f")
    assert np.linalg.norm(policy.predict(frame)[:3]) > 0.5  # the tiny net points down whatever it sees


def test_a_measured_gate_reaches_the_controller_through_the_policy(tmp_path, blank_dataset):
    """policy.json ``presence.threshold`` -> ``Policy.presence_threshold`` -> the loop's gate; none -> fallback."""
    from servonet.control import ControlConfig, ServoController

    ckpt = make_tiny_checkpoint(tmp_path / "train" / "checkpoints" / "best.ckpt", 1.0, 0)
    meta = export_policy(ckpt, tmp_path / "p", role="coarse", dataset=blank_dataset, frames=4, presence=None)
    assert "presence" not in meta  # not measured
    cfg = ControlConfig(presence_threshold=0.25)
    assert Policy.load(tmp_path / "p").presence_threshold is None
    assert ServoController({"coarse": Policy.load(tmp_path / "p")}, cfg).presence["coarse"] == 0.25
    meta["presence"] = {"threshold": 0.42}
    (tmp_path / "p" / "policy.json").write_text(json.dumps(meta))
    policy = Policy.load(tmp_path / "p")
    assert policy.presence_threshold == 0.42
    assert ServoController({"coarse": policy}, cfg).presence["coarse"] == 0.42
    assert ServoController({"coarse": policy}, ControlConfig(presence_from_policy=False)).presence["coarse"] == 0.25
