"""The hardware path against the twin in-process, compared with the same episode on the in-process sim rig.

The servo loop on the hardware rig (Meca500 adapter over TCP + USB adapter on the MJPEG
stream) against the protocol twin.
"""

from __future__ import annotations

import pytest
from omegaconf import OmegaConf

from conftest import compose_app
from servonet.control import ControlConfig, run_episode
from servonet.deploy import Policy
from servonet.rig import open_rig

pytestmark = [pytest.mark.slow, pytest.mark.timeout(120)]

START = [236.0, 4.0, 52.0, 0.0, 90.0, 0.0]  # as tests/test_control_episode.py: a short descent
DIE = (238.0, 2.0, 0.0)


def test_hardware_path_against_twin_matches_in_process_sim(tiny_policies, start_twin, tmp_path):
    policies = {"coarse": Policy.load(tiny_policies.coarse), "refine": Policy.load(tiny_policies.refine)}
    sim_cfg = {"robot": {"kind": "sim"}, "camera": {"kind": "sim"}, "world": {}, "force_sensor": {"kind": "none"}}
    with open_rig(sim_cfg) as rig:
        sim = run_episode(rig, policies, ControlConfig(), start_pose=START, die=DIE).summary

    twin = start_twin("mjpeg_port=0", f"die=[{DIE[0]},{DIE[1]},{DIE[2]}]")
    hw_cfg = compose_app(
        "servo",
        [
            "robot=meca500",
            f"robot.address={twin.address}",
            "robot.handle_sigint=false",
            "robot.confirm_target_placement=false",
            f"robot.target_snapshot_dir={tmp_path}",
            "camera=usb",
            f"camera.source={twin.stream_url}",
            "policy.coarse=unused",
        ],
    )
    with open_rig(hw_cfg) as rig:
        assert rig.world is None  # the real-hardware code path: no sim objects in this rig
        hw = run_episode(
            rig, policies, OmegaConf.to_object(hw_cfg.control), start_pose=START, die=DIE, max_duration_s=30.0
        ).summary
    twin_error_mm = twin.rig.world.tcp_die_error_mm()  # measured in the twin's own world

    assert sim["stop_reason"] in ("reached", "arrived_off_target")
    # hardware knows no die position: it stopped at z_a, but whether it reached the die is unknown
    assert hw["final_error_mm"] is None and hw["stop_reason"] == "arrived_unverified" and hw["reached"] is None
    assert twin_error_mm == pytest.approx(sim["final_error_mm"], abs=1.5)
    assert "STALE_FRAME" not in hw["safety_events"]  # the MJPEG stream kept up with the loop
    print(
        f"final xy error: in-process sim {sim['final_error_mm']:.2f} mm, "
        f"hardware path via twin {twin_error_mm:.2f} mm ({hw['steps']} vs {sim['steps']} steps)"
    )
