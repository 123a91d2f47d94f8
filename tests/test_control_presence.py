"""The presence gate's hysteresis (servonet.control.presence): start at the gate, continue above a fraction."""

import numpy as np
import pytest

from servonet.control import ControlConfig, PresenceLatch, ServoController
from servonet.devices import Frame
from servonet.errors import ConfigError
from servonet.kinematics import inverse_kinematics

IMG = np.zeros((8, 8, 3), np.uint8)
BASE = np.array([255.0, 0.0, 190.0, 0.0, 90.0, 0.0])


def test_latch_starts_at_the_gate_continues_above_the_fraction_and_rearms_below_it():
    latch = PresenceLatch({"coarse": 0.6}, release_fraction=0.8)  # release at 0.48
    norms = [0.55, 0.60, 0.50, 0.481, 0.47, 0.50, 0.59, 0.61, 0.49]
    # 0.55 < 0.6: not started; 0.6 starts; 0.5 / 0.481 >= 0.48 continue (a plain gate holds them);
    # 0.47 holds and re-arms, so 0.5 and 0.59 hold again (a latch that never re-arms moves);
    # 0.61 starts again, 0.49 continues.
    assert [latch.allows("coarse", n) for n in norms] == [False, True, True, True, False, False, False, True, True]
    assert latch.release_threshold("coarse") == pytest.approx(0.48)


def test_fraction_one_is_the_plain_gate_and_reset_forgets():
    rng = np.random.default_rng(0)
    norms = rng.uniform(0.0, 1.0, 500)
    plain = PresenceLatch({"coarse": 0.5, "refine": 0.0}, release_fraction=1.0)
    assert [plain.allows("coarse", n) for n in norms] == list(norms >= 0.5)
    assert all(plain.allows("refine", n) for n in norms)  # a 0 gate is no gate
    latch = PresenceLatch({"coarse": 0.5}, release_fraction=0.5)
    assert latch.allows("coarse", 0.9) and latch.allows("coarse", 0.3)
    latch.reset()
    assert not latch.allows("coarse", 0.3)  # a new episode needs the full gate
    assert not latch.allows("coarse", float("nan"))


def test_the_release_never_goes_under_the_floor_nor_over_the_gate():
    """A policy's blank max floors the release: a frame as weak as a blank table holds the arm."""
    latch = PresenceLatch({"coarse": 0.55, "refine": 0.4}, release_fraction=0.25, floors={"coarse": 0.25})
    assert latch.release_threshold("coarse") == pytest.approx(0.25)  # 0.25 x 0.55 = 0.1375 floored
    assert latch.release_threshold("refine") == pytest.approx(0.1)  # no floor given: 0
    norms = [0.56, 0.30, 0.26, 0.249, 0.30]
    # starts at 0.56, continues at 0.30 / 0.26 (>= 0.25), 0.249 looks blank: held and re-armed, 0.30 < 0.55 held
    assert [latch.allows("coarse", n) for n in norms] == [True, True, True, False, False]
    capped = PresenceLatch({"coarse": 0.5}, release_fraction=0.5, floors={"coarse": 0.7})
    assert capped.release_threshold("coarse") == pytest.approx(0.5)  # a floor above the gate: the plain gate
    for floors in ({"coarse": -0.1}, {"coarse": float("nan")}):
        with pytest.raises(ConfigError, match="floors"):
            PresenceLatch({"coarse": 0.5}, 0.5, floors)


@pytest.mark.parametrize("fraction", [0.0, -0.1, 1.01, float("nan")])
def test_release_fraction_outside_zero_one_is_refused(fraction):
    with pytest.raises(ConfigError, match="presence_release_fraction"):
        ControlConfig(presence_release_fraction=fraction)
    with pytest.raises(ConfigError):
        PresenceLatch({"coarse": 0.5}, fraction)


class Sequence:
    """A predictor whose raw linear output is straight down at a scripted norm per call."""

    def __init__(self, norms, threshold=None, blank_max=None):
        self.norms = list(norms)
        self.calls = 0
        self.presence_threshold = threshold  # a measured gate, as an exported policy carries it
        self.presence_blank_max = blank_max

    def predict(self, image):
        n = self.norms[min(self.calls, len(self.norms) - 1)]
        self.calls += 1
        return np.array([0.0, 0.0, -n, 0.0, 0.0, 0.0])


def _speeds(cfg: ControlConfig, norms, predictor=None) -> list[float]:
    """The commanded TCP z speed per tick, mm/s, the arm held at the base pose."""
    ctl = ServoController({"coarse": predictor or Sequence(norms)}, cfg)
    q = inverse_kinematics(BASE, np.zeros(6))
    out = [
        abs(ctl.tick(q, Frame(IMG, k * cfg.dt_s, k), None, k * cfg.dt_s).record["twist_vz_mm_s"])
        for k in range(len(norms))
    ]
    ctl.reset()
    out.append(abs(ctl.tick(q, Frame(IMG, 0.0, 0), None, 0.0).record["twist_vz_mm_s"]))  # replays norms[-1]: re-armed
    return out


def test_controller_sags_under_the_gate_keep_moving_only_with_the_hysteresis():
    """The vary_all miss (b): the norm sags from 0.65 to 0.52 mid-approach under a 0.6 gate."""
    norms = [0.40, 0.65, 0.52, 0.52, 0.30, 0.52]
    v = ControlConfig().gains.coarse.linear_mm_s
    plain = _speeds(ControlConfig(presence_threshold=0.6, presence_release_fraction=1.0), norms)
    latched = _speeds(ControlConfig(presence_threshold=0.6, presence_release_fraction=0.8), norms)
    assert plain == pytest.approx([0, v, 0, 0, 0, 0, 0])
    # 0.52 >= 0.48 continues; 0.30 holds and re-arms, so the next 0.52 holds; reset re-arms too.
    assert latched == pytest.approx([0, v, v, v, 0, 0, 0])


def test_controller_releases_at_the_policys_blank_max_not_under_it():
    """A measured gate 0.55 with blank max 0.25: at a 0.25 fraction the release is the blank max, not 0.1375."""
    norms = [0.60, 0.30, 0.20, 0.30]
    v = ControlConfig().gains.coarse.linear_mm_s
    cfg = ControlConfig(presence_release_fraction=0.25)
    floored = _speeds(cfg, norms, Sequence(norms, threshold=0.55, blank_max=0.25))
    unfloored = _speeds(cfg, norms, Sequence(norms, threshold=0.55))
    ignored = _speeds(  # presence_from_policy=false: the configured gate, no floor
        ControlConfig(presence_release_fraction=0.25, presence_from_policy=False, presence_threshold=0.55),
        norms,
        Sequence(norms, threshold=0.9, blank_max=0.5),
    )
    assert floored == pytest.approx([v, v, 0, 0, 0])  # 0.20 < 0.25 holds and re-arms; 0.30 < 0.55 then
    assert unfloored == pytest.approx([v, v, v, v, 0])  # 0.20 >= 0.1375 continues
    assert ignored == unfloored
