"""The last millimetres' lateral offset from the die's image (issue 12): offsets, gates, refusals, closed loop."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from servonet.control import ControlConfig, ServoController, run_episode
from servonet.control.image_xy import ImageXY, ImageXYConfig
from servonet.devices import Frame
from servonet.errors import ConfigError, PolicyError
from servonet.heads import DIRECTION, OFFSET, HeadSpec
from servonet.kinematics import inverse_kinematics, yawed_pose
from servonet.rig import open_rig
from servonet.vision import ReferenceView, detect_die
from servonet.vision.config import DieDetectConfig

SIM = {"robot": {"kind": "sim"}, "camera": {"kind": "sim"}, "world": {}, "force_sensor": {"kind": "none"}}
SEED_Q = np.array([0.0, -7.93, 36.36, 0.0, -28.43, 0.0])
HEIGHTS = (17.0, 25.0, 33.0)
TCP = (255.0, 0.0)
DETECT = DieDetectConfig()


@pytest.fixture(scope="module")
def world():
    from servonet.sim import SimWorld, WorldConfig

    w = SimWorld(WorldConfig())
    yield w
    w.close()


def _seen(world, z_mm: float, die_xy: tuple[float, float], tool_yaw_deg: float = 0.0, die_yaw_deg: float = 10.0):
    world.set_joints(inverse_kinematics(yawed_pose(np.r_[TCP, z_mm, 0.0, 90.0, 0.0], tool_yaw_deg), SEED_Q))
    world.place_die(die_xy[0], die_xy[1], die_yaw_deg)
    return detect_die(world.render_endoscope(), DETECT)


@pytest.fixture(scope="module")
def reference(world) -> ReferenceView:
    """An oracle goal view: the die rendered under the TCP, J by central differences of the die's place (±1 mm)."""
    p0, areas, jacs = [], [], []
    for z in HEIGHTS:
        under = _seen(world, z, TCP)
        p0.append((under.u_px, under.v_px))
        areas.append(under.area_px)
        cols = []
        for axis in (0, 1):
            step = np.eye(2)[axis]
            plus, minus = _seen(world, z, tuple(TCP + step)), _seen(world, z, tuple(TCP - step))
            cols.append([(plus.u_px - minus.u_px) / 2.0, (plus.v_px - minus.v_px) / 2.0])
        jacs.append(tuple(map(tuple, np.array(cols).T)))
    k = len(HEIGHTS)
    u, v = zip(*p0, strict=True)
    return ReferenceView(HEIGHTS, u, v, tuple(areas), (1,) * k, (0.0,) * k, (480, 640), DETECT, tuple(jacs))


def _xy(reference, **cfg) -> ImageXY:
    return ImageXY(ImageXYConfig(enabled=True, **cfg), reference, 17.0, "the sim's goal view")


# Relative error allowed per height: from 21 mm up the blob moves as a similarity of the die's place
# (measured: <= 13 % turned by 30 deg with J interpolated between heights, <= 1 % at the heights
# themselves); at z_a the die is ~340 px across in 480 rows and its image no longer moves linearly
# (measured: up to 32 % for 2.2 mm turned). Not turning the offset by the tool's yaw is 52 % off.
# Above the top reference height (33 mm) the view is extrapolated (measured: <= 3 % at 36 and 39 mm).
@pytest.mark.parametrize(
    ("z_mm", "tolerance"),
    [(17.0, 0.35), (21.0, 0.15), (25.0, 0.05), (29.0, 0.15), (33.0, 0.05), (36.0, 0.05), (39.0, 0.05)],
)
def test_the_image_offset_is_where_the_sim_put_the_die(world, reference, z_mm, tolerance):
    """Oracle: the die placed off the TCP in the sim; a turned tool sees it turned (the offset is base-frame)."""
    xy = _xy(reference)
    for offset in [(0.0, 0.0), (1.0, 0.0), (0.0, -1.0), (-1.2, 0.8), (0.3, -0.2), (2.0, 1.0)]:
        for tool_yaw in (0.0, 30.0):
            seen = _seen(world, z_mm, tuple(np.add(TCP, offset)), tool_yaw)
            got = xy._measure(seen, np.r_[TCP, z_mm, tool_yaw])
            assert got is not None, (z_mm, offset, tool_yaw)
            error = np.linalg.norm(got - offset)
            assert error <= tolerance * np.linalg.norm(offset) + 0.02, (z_mm, offset, tool_yaw, got)


def test_a_late_frame_counts_from_where_the_tcp_was_when_it_was_taken_and_a_lost_one_holds_briefly(world, reference):
    xy = _xy(reference)
    seen = _seen(world, 25.0, (TCP[0] + 1.0, TCP[1] - 0.5))  # taken with the TCP at TCP, die 1, -0.5 mm off
    moved = np.add(TCP, [0.4, -0.3])  # the TCP has moved since
    got = xy.offset_mm([seen], np.r_[TCP, 25.0, 0.0], moved, 0.0)
    np.testing.assert_allclose(got, [0.6, -0.2], atol=0.02 + 0.05 * np.hypot(1.0, 0.5))
    assert xy.offset_mm([seen], np.r_[TCP, 25.0, 0.0], np.array(TCP), 0.0) - got == pytest.approx([0.4, -0.3])
    # the die lost in a later frame: the last that counted, less the TCP's move since, for hold_s
    later = np.add(TCP, [0.7, -0.5])
    held = xy.offset_mm([], np.r_[later, 22.0, 0.0], later, 0.25)
    assert held == pytest.approx(got - [0.3, -0.2])
    assert xy.offset_mm([], np.r_[later, 22.0, 0.0], later, 0.31) is None  # past hold_s = 0.3 s
    assert _xy(reference, hold_s=0.0).offset_mm([], np.r_[later, 22.0, 0.0], later, 0.0) is None
    xy.reset()
    assert xy.offset_mm([], np.r_[later, 22.0, 0.0], later, 0.25) is None


def test_only_a_detection_that_can_be_the_die_counts(world, reference):
    def offset(seen, z_mm, **cfg):  # a fresh module each: nothing held from the call before
        blobs = [] if seen is None else [seen]
        return _xy(reference, **cfg).offset_mm(blobs, np.r_[TCP, z_mm, 0.0], np.array(TCP), 0.0)

    cut = _seen(world, 17.0, (TCP[0] + 4.0, TCP[1]), die_yaw_deg=0.0)  # ~90 px past the 71 px margin
    assert cut.on_border and offset(cut, 17.0) is None
    high = _seen(world, 33.0, TCP)  # the die's size at 33 mm (0.39x z_a's), claimed for a frame taken at z_a
    assert offset(high, 33.0) is not None and offset(high, 17.0) is None
    far = _seen(world, 29.0, (TCP[0] + 1.5, TCP[1]))
    assert offset(far, 29.0, max_offset_mm=2.0) is not None and offset(far, 29.0, max_offset_mm=1.0) is None
    assert offset(None, 29.0) is None
    xy = _xy(reference)
    assert xy.applies(17.0 + 22.0) and not xy.applies(17.0 + 22.1)
    assert not ImageXY(ImageXYConfig(), None, 17.0, "-").applies(17.0)  # off: never


def test_of_the_blobs_in_view_the_square_die_sized_one_nearest_under_the_tcp_counts():
    """Bright blobs of the die's area: a disc and an oblong box never drive; of two squares, the nearer does."""
    import cv2

    from servonet.vision import detect_blobs

    k = len(HEIGHTS)  # a synthetic goal view: the die 40 px square anywhere, 10 px/mm, base x down the rows
    view = ReferenceView(
        HEIGHTS,
        (320.0,) * k,
        (240.0,) * k,
        (1600.0,) * k,
        (1,) * k,
        (0.0,) * k,
        (480, 640),
        DETECT,
        (((0.0, 10.0), (10.0, 0.0)),) * k,
    )

    def px(dx_mm: float, dy_mm: float) -> tuple[int, int]:
        return round(320 + 10 * dy_mm), round(240 + 10 * dx_mm)

    def square(img, dx_mm, dy_mm):
        u, v = px(dx_mm, dy_mm)
        return cv2.rectangle(img, (u - 20, v - 20), (u + 19, v + 19), (255, 255, 255), -1)

    def offset(img):
        return _xy(view).offset_mm(detect_blobs(img, DETECT), np.r_[TCP, 25.0, 0.0], np.array(TCP), 0.0)

    die = square(np.zeros((480, 640, 3), np.uint8), 4.0, -3.0)
    assert offset(die) == pytest.approx([4.0, -3.0], abs=0.06)
    disc = cv2.circle(die.copy(), px(-3.0, -3.0), 23, (255, 255, 255), -1)  # ~1600 px², circularity 0.91
    u, v = px(1.0, 4.0)
    oblong = cv2.rectangle(die.copy(), (u - 28, v - 14), (u + 27, v + 13), (255, 255, 255), -1)  # 1568 px², 2:1
    for img in (disc, oblong):
        assert len(detect_blobs(img, DETECT)) == 2 and offset(img) == pytest.approx([4.0, -3.0], abs=0.06)
    twin = square(die.copy(), -1.0, 1.0)  # a die-like square nearer under the TCP: it drives (it looks like the die)
    assert offset(twin) == pytest.approx([-1.0, 1.0], abs=0.06)
    small = cv2.rectangle(np.zeros((480, 640, 3), np.uint8), (300, 220), (319, 239), (255, 255, 255), -1)
    assert offset(small) is None  # a square a quarter of the die's area


def test_a_reference_view_that_cannot_serve_is_refused_with_what_to_do(reference):
    with pytest.raises(PolicyError, match=r"reference view with its image Jacobian .*re-export"):
        _xy(None)
    with pytest.raises(PolicyError, match=r"re-export"):
        _xy(dataclasses.replace(reference, jacobian_px_mm=None))
    flat = dataclasses.replace(reference, jacobian_px_mm=(((1.0, 2.0), (2.0, 4.0)),) * len(HEIGHTS))
    with pytest.raises(PolicyError, match=r"singular image Jacobian"):
        _xy(flat)
    low = dataclasses.replace(
        reference, **{f: getattr(reference, f)[:2] for f in ("heights_mm", "u_px", "v_px", "area_px", "count")}
    )
    with pytest.raises(PolicyError, match=r"below_mm=22 needs the reference view from z = 17 to within 10 mm of 39"):
        _xy(low)
    assert _xy(low, below_mm=18.0).applies(35.0)  # 10 mm above its top height: extrapolated
    bad_settings = ({"below_mm": 0.0}, {"max_offset_mm": -1.0}, {"max_circularity": 0.0})
    for bad in (*bad_settings, {"area_ratio": [1.0, 1.5]}, {"area_ratio": [0.8]}):
        with pytest.raises(ConfigError):
            ImageXYConfig(**bad)


class AimingOff:
    """A refine net that aims ``bias`` mm beside the die: the true unit direction to a point off it."""

    head = HeadSpec(DIRECTION)

    def __init__(self, rig, die, z_a_mm: float, bias_mm, reference):
        self.rig, self.die, self.z_a, self.bias, self.reference = rig, die, z_a_mm, bias_mm, reference

    def predict(self, image):
        pose = np.asarray(self.rig.robot.pose(), dtype=float)
        d = np.array([self.die[0] + self.bias[0], self.die[1] + self.bias[1], self.z_a]) - pose[:3]
        return np.r_[d / np.linalg.norm(d), 0.0, 0.0, 0.0]

    def reference_view(self):
        return self.reference


def _fast_law(image_xy: bool) -> ControlConfig:
    cfg = ControlConfig(direction_law="fk_height", dt_s=1 / 30)  # two_network_fk's law
    cfg.offset.gain_per_s, cfg.offset.min_linear_mm_s, cfg.offset.aim_below_mm = 5.0, 20.0, 0.01
    cfg.image_xy.enabled = image_xy
    return cfg


def test_a_direction_policy_at_constant_gains_is_refused_under_the_image_xy(reference):
    cfg = ControlConfig()
    cfg.image_xy.enabled = True
    policy = AimingOff(None, (0.0, 0.0, 0.0), 17.0, (0.0, 0.0), reference)
    with pytest.raises(PolicyError, match=r"coarse policy .*constant gains.*direction_law=fk_height"):
        ServoController({"coarse": policy}, cfg)
    blind = type("Blind", (), {"head": HeadSpec(DIRECTION), "predict": lambda self, image: np.zeros(6)})()
    with pytest.raises(PolicyError, match=r"reference view with its image Jacobian"):
        ServoController({"coarse": policy, "refine": blind}, _fast_law(True))  # the refine net finishes


def test_the_loop_lands_on_the_die_the_network_misses_by_a_millimetre_and_a_half(reference):
    """A net that aims 1.5 mm beside the die lands there without the image xy and on the die with it."""
    die, bias = (258.0, -4.0, 10.0), (1.2, -0.9)
    start = [die[0] - 6.0, die[1] + 5.0, 45.0, 0.0, 90.0, 0.0]
    errors = {}
    for on in (False, True):
        with open_rig(SIM) as rig:
            net = AimingOff(rig, die, 17.0, bias, reference)
            res = run_episode(rig, {"coarse": net, "refine": net}, _fast_law(on), start_pose=start, die=die)
        s, df = res.summary, res.steps
        assert s["stop_reason"] == ("reached" if on else "arrived_off_target") and s["max_joint_speed_ratio"] <= 1.0, s
        errors[on] = s["final_error_mm"]
        used = df["image_dx_mm"].notna().to_numpy()
        low = (df["tcp_z_mm"] <= 17.0 + ImageXYConfig().below_mm).to_numpy() & (df["branch"] == "cnn").to_numpy()
        assert used.sum() == (low.sum() if on else 0)  # every tick below the hand-over, and only there
    assert errors[False] == pytest.approx(1.5, abs=0.1)  # where the net aimed
    # what is left: the image's offset read ~35 % short in the last mm (the die ~340 px across, J
    # from 1 mm steps; see the tolerance at 17 mm above), so the last step falls short of it
    assert errors[True] < 0.08, errors


def test_under_the_image_xy_the_offset_head_descends_by_fk_height(world, reference):
    """An offset net whose dz says 40 mm at 8 mm above z_a: the law takes the image's xy and FK's height."""

    class FarOffset:
        head = HeadSpec(OFFSET, arrival_z_mm=17.0)

        def predict(self, image):
            return np.array([0.0, 0.0, -40.0, 0.0, 0.0, 0.0])

        def reference_view(self):
            return reference

    cfg = _fast_law(True)
    loop = ServoController({"coarse": FarOffset(), "refine": FarOffset()}, cfg)
    q = inverse_kinematics(np.r_[TCP, 25.0, 0.0, 90.0, 0.0], SEED_Q)
    world.set_joints(q)
    world.place_die(TCP[0] + 1.0, TCP[1], 10.0)
    rec = loop.tick(q, Frame(world.render_endoscope(), 0.0, 0), None, 0.0).record
    assert rec["image_dx_mm"] == pytest.approx(1.0, abs=0.06)
    k, aim = cfg.offset.gain_per_s, cfg.offset.aim_below_mm
    assert rec["twist_vz_mm_s"] == pytest.approx(-k * (8.0 + aim), rel=0.02)  # the net's dz: capped at -80
    assert rec["twist_vx_mm_s"] == pytest.approx(k * rec["image_dx_mm"], rel=0.02)
