"""The mount calibration on the simulated rig, against renders of the nominal mount (the oracle)."""

from __future__ import annotations

import numpy as np
import pytest

from servonet.evaluation.ibvs import die_view_at
from servonet.evaluation.mount_calibration import calibrate_mount
from servonet.sim.variation import MountDraw, Variation
from servonet.vision.config import DieDetectConfig
from servonet.vision.die import detect_die
from servonet.vision.reference import ReferenceView

GOAL = np.array([255.0, 0.0, 17.0, 0.0, 90.0, 0.0])
HEIGHTS = (17.0, 25.0, 33.0)
DETECT = DieDetectConfig()


@pytest.fixture(scope="module")
def rig():
    from conftest import compose_app
    from servonet.rig import open_rig

    with open_rig(compose_app("evaluate", ["baseline=two_network", "out=unused"])) as r:
        yield r


def _at(z_mm: float) -> np.ndarray:
    pose = GOAL.copy()
    pose[2] = z_mm
    return pose


def _die(rig, z_mm: float, mount: MountDraw | None):
    """The die's features seen with ``mount`` (None: nominal) at TCP height ``z_mm`` over it, and the frame."""
    rig.world.set_variation(Variation(seed=0, mount=mount))
    f = die_view_at(rig, _at(z_mm), DETECT, 0.05, 30.0, "test view")
    return f, rig.camera.read().image


@pytest.fixture(scope="module")
def reference(rig) -> ReferenceView:
    """The goal view of the nominal mount, as the training data would give it."""
    rig.robot.move_pose(GOAL)
    rig.robot.wait_idle(30.0)
    rig.place_target(float(GOAL[0]), float(GOAL[1]), 0.0)
    views = [_die(rig, h, None)[0] for h in HEIGHTS]
    k = len(HEIGHTS)
    return ReferenceView(
        HEIGHTS,
        tuple(f.u_px for f in views),
        tuple(f.v_px for f in views),
        tuple(f.area_px for f in views),
        (1,) * k,
        (0.0,) * k,
        (480, 640),
        DETECT,
    )


@pytest.mark.parametrize(
    "mount",
    [
        MountDraw(2.0, 30.0, (0.0, 0.0, 0.0)),  # tilt only
        MountDraw(0.0, 0.0, (0.0, 1.0, -1.0)),  # lateral lens offset only (tool y, z)
        MountDraw(1.8, 210.0, (0.7, -0.9, 0.8)),  # both, with an axial offset (tool x)
    ],
    ids=["tilt", "offset", "both"],
)
def test_calibration_recovers_the_nominal_mount_view(rig, reference, mount):
    rig.world.set_variation(Variation(seed=0, mount=mount))
    c = calibrate_mount(rig, reference, GOAL, 0.05, 30.0)
    assert rig.world.die_xy_mm() == pytest.approx(GOAL[:2])  # the die was placed under the TCP
    depth_za = 17.0 + c.depth_offset_mm
    assert depth_za == pytest.approx(27.0 - mount.offset_mm[0], abs=1.5)  # lens 26 mm above the TCP, die top 16 mm
    a, b_at_za = np.abs(c.a_px), np.abs(np.asarray(c.b_px_mm)) / depth_za
    if mount.tilt_deg == 0.0:  # an offset is all 1/Z (measured: a 0.65 px, b / Z_a 21.3 px)
        assert np.linalg.norm(a) < 0.05 * np.linalg.norm(b_at_za) and b_at_za.max() > 10.0
    if not any(mount.offset_mm):
        # a tilt is mostly constant (a ~ f tan 2 deg = 21 px; measured 19.7 px and b / Z_a 3.9 px: the centroid
        # of the big, obliquely seen die is not the image of its centre, and its image shrinks as 1/Z)
        assert np.linalg.norm(b_at_za) < 0.25 * np.linalg.norm(a) and a.max() > 10.0
    for z in (17.0, 21.0, 29.0):  # the calibration's own heights and two between them
        nominal, _ = _die(rig, z, None)
        seen, image = _die(rig, z, mount)
        corrected = detect_die(c.apply(image, z), DETECT)
        before = np.hypot(seen.u_px - nominal.u_px, seen.v_px - nominal.v_px)
        after = np.hypot(corrected.u_px - nominal.u_px, corrected.v_px - nominal.v_px)
        assert before > 10.0  # the mount moved the die's image (22-38 px)
        # the blob's edges are whole pixels (no anti-aliasing): the centroid of an axis-aligned square moves in
        # 0.5 px steps, so 0.71 px is one step on both axes (measured at z_a: <= 0.46 px)
        assert after < (0.5 if z == 17.0 else 0.75), f"z = {z}: {before:.2f} px off before, {after:.2f} px after"


@pytest.mark.slow  # builds the varied world's table textures
def test_an_episode_calibrates_under_its_own_mount_only_and_gets_its_world_back(reference):
    from conftest import compose_app
    from servonet.control import ControlConfig
    from servonet.evaluation.mount_calibration import episode_mount_correction
    from servonet.rig import open_rig

    with open_rig(compose_app("evaluate", ["world=varied", "baseline=two_network", "out=unused"])) as rig:
        rig.world.vary(11, anchor_xy_mm=(245.0, 20.0))
        episode_world = rig.world.variation
        assert set(episode_world.factors()) >= {"light", "table", "mount", "clutter"}
        c = episode_mount_correction(rig, ControlConfig(), GOAL, 30.0, reference, (245.0, 20.0))
        assert rig.world.variation == episode_world  # the episode runs in its whole world again
        rig.world.set_variation(Variation(seed=episode_world.seed, mount=episode_world.mount))
        alone = calibrate_mount(rig, reference, GOAL, 0.05, 30.0)
    for z in (17.0, 40.0):
        assert np.linalg.norm(c.shift_px(z) - alone.shift_px(z)) < 0.05
    assert np.linalg.norm(c.shift_px(17.0)) > 5.0  # the drawn mount is corrected


class _TaughtError(Exception):
    """Stops an episode at the IBVS teach (what the world held then is the test's answer)."""


@pytest.mark.slow  # builds the varied world's table textures
@pytest.mark.parametrize("under_mount", [True, False])
def test_ibvs_is_taught_under_the_episode_mount_where_the_scenario_calibrates(monkeypatch, under_mount):
    """IBVS's teach is its calibration: where the scenario calibrates it sees the episode's mount, else nominal."""
    from conftest import compose_app
    from servonet.evaluation.ibvs import IBVSPolicy
    from servonet.evaluation.plan import EpisodePlan

    seen = []

    def teach(rig, *args, **kwargs):
        seen.append(rig.world.variation)
        raise _TaughtError

    monkeypatch.setattr(IBVSPolicy, "teach", teach)
    switch = f"scenarios.vary_mount.calibrate_mount={str(under_mount).lower()}"
    cfg = compose_app("evaluate", ["scenario=vary_mount", switch, "baseline=ibvs", "episodes=1", "out=unused"])
    plan = EpisodePlan(cfg)
    with pytest.raises(_TaughtError):
        plan.episode(("vary_mount", "IBVS", 0))
    (world,) = seen
    assert world.light is None and world.table is None and world.clutter is None  # a lit, clear cell
    assert (world.mount is not None) == under_mount
