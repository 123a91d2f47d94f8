"""The offset head (issue 12): labels from the stored poses, training/export, the proportional law, refusals."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from conftest import TINY_TRAIN_OVERRIDES, compose_app
from servonet.config_utils import as_schema
from servonet.control import ControlConfig, ServoController, run_episode
from servonet.control.offset_law import OffsetLawConfig, direction_offset, offset_twist
from servonet.data import load_dataset
from servonet.data.offset import offset_labels, rotation_vector_deg
from servonet.errors import ConfigError, DatasetError, PolicyError
from servonet.heads import OFFSET, HeadSpec, split_model
from servonet.kinematics import euler_xyz_to_matrix, forward_kinematics
from servonet.models.config import ModelConfig
from servonet.rig import open_rig

SIM = {"robot": {"kind": "sim"}, "camera": {"kind": "sim"}, "world": {}, "force_sensor": {"kind": "none"}}
BASE = [255.0, 0.0, 190.0, 0.0, 90.0, 0.0]


class OffsetOracle:
    """The true offset from the sim (TCP pose read from the arm, the die's hover pose at z_a)."""

    head = HeadSpec(OFFSET)

    def __init__(self, rig, goal_mm):
        self.rig, self.goal_mm = rig, np.asarray(goal_mm, dtype=float)

    def predict(self, image):
        pose = np.asarray(self.rig.robot.pose(), dtype=float)
        return np.r_[self.goal_mm - pose[:3], 0.0, 0.0, 0.0]


class DirectionOracle(OffsetOracle):
    """The true unit direction to the hover pose (what a perfect direction network outputs)."""

    head = HeadSpec()

    def predict(self, image):
        offset = super().predict(image)[:3]
        return np.r_[offset / np.linalg.norm(offset), 0.0, 0.0, 0.0]


# ---------------------------------------------------------------- labels
def test_rotation_vector_of_known_rotations():
    assert np.allclose(rotation_vector_deg(euler_xyz_to_matrix([0, 0, 30])), [0, 0, 30], atol=1e-9)
    assert np.allclose(rotation_vector_deg(euler_xyz_to_matrix([-70, 0, 0])), [-70, 0, 0], atol=1e-9)
    assert np.allclose(rotation_vector_deg(np.eye(3)), 0.0)
    # a composed rotation: the vector's norm is the angle of the rotation (trace formula)
    rot = euler_xyz_to_matrix([20, -35, 50])
    angle = np.rad2deg(np.arccos((np.trace(rot) - 1) / 2))
    vec = rotation_vector_deg(rot)
    assert np.linalg.norm(vec) == pytest.approx(angle, abs=1e-9)
    axis = np.deg2rad(vec) / np.linalg.norm(np.deg2rad(vec))
    assert np.allclose(rot @ axis, axis, atol=1e-9)  # the axis is the rotation's fixed direction


def test_offset_labels_agree_with_fk_of_the_recorded_joints(tiny_refine_dataset):
    meta, table = load_dataset(tiny_refine_dataset)
    labels = offset_labels(meta, table, tiny_refine_dataset)
    z_a = meta["grid"]["z_arrival_mm"]
    plan = {t["trajectory"]: t for t in meta["trajectories"]}  # the die's placement, written at collection
    q = np.stack([table.floats[f"q{i}_deg"] for i in range(1, 7)], axis=1)
    worst_mm = worst_deg = 0.0
    for k in range(len(table)):
        traj = plan[int(table.ints["trajectory"][k])]
        tcp = forward_kinematics(q[k])
        goal = np.array([traj["die_x_mm"], traj["die_y_mm"], z_a])  # the die sits under the hover pose
        worst_mm = max(worst_mm, float(np.abs(labels[k, :3] - (goal - tcp[:3, 3])).max()))
        r_goal = euler_xyz_to_matrix(meta["grid"]["base_pose"][3:])
        worst_deg = max(worst_deg, float(np.abs(labels[k, 3:] - rotation_vector_deg(r_goal @ tcp[:3, :3].T)).max()))
    assert worst_mm < 0.02 and worst_deg < 0.02  # the pose columns are the FK of the joints (rounding)
    assert labels[:, 2].min() < -20.0 and labels[:, 2].max() <= 0.0  # from z 40 down to z_a = 17
    # old folders without the grid are refused, naming meta.json
    with pytest.raises(DatasetError, match=r"meta.json: no grid .*model.head=direction"):
        offset_labels({k: v for k, v in meta.items() if k != "grid"}, table, tiny_refine_dataset)


# ---------------------------------------------------------------- config
def test_head_and_law_settings_are_validated():
    arch = {"conv_filters": [4], "dense_units": 8}
    with pytest.raises(ConfigError, match=r"ModelConfig.head='offsett' is not one of \['direction', 'offset'\]"):
        as_schema({**arch, "head": "offsett"}, ModelConfig)
    model = as_schema({**arch, "head": "offset", "offset_scale_mm": 25}, ModelConfig)
    assert split_model(vars(model))[1] == HeadSpec(OFFSET, 25.0, 10.0)
    assert split_model(arch)[1] == HeadSpec()  # a checkpoint from before issue 12: direction
    with pytest.raises(ConfigError, match="offset_scale_mm"):
        as_schema({**arch, "head": "offset", "offset_scale_mm": 0}, ModelConfig)
    with pytest.raises(ConfigError, match=r"offset_near_mm=2.0 weighs the offset head's loss; head='direction'"):
        as_schema({**arch, "offset_near_mm": 2.0}, ModelConfig)
    near = as_schema({**arch, "head": "offset", "offset_near_mm": 2.0}, ModelConfig)
    assert "offset_near_mm" not in split_model(vars(near))[0]  # a loss setting, not the architecture
    with pytest.raises(ConfigError, match="gain_per_s"):
        OffsetLawConfig(gain_per_s=0.0)
    with pytest.raises(ConfigError, match="z_source"):
        OffsetLawConfig(z_source="camera")
    with pytest.raises(ConfigError, match="aim_below_mm"):  # an aim under the safety floor
        ControlConfig(offset=OffsetLawConfig(aim_below_mm=3.0))


def test_the_near_weighted_loss_counts_the_last_millimetres_as_the_far_ones():
    import torch

    from servonet.models import VelocityRegressor

    optim = {"lr": 1e-3, "plateau_factor": 0.5, "plateau_patience": 1, "min_lr": 1e-6}
    arch = {
        "conv_filters": [4],
        "kernel_size": 3,
        "dense_units": 8,
        "dropout": 0.0,
        "head": "offset",
        "offset_scale_mm": 25.0,
    }
    plain = VelocityRegressor(arch, [16, 16], optim)
    near = VelocityRegressor({**arch, "offset_near_mm": 2.0}, [16, 16], optim)
    # two rows, 20 mm and 0 mm above the arrival (labels in network units: mm / 25), each 0.1 off in x
    labels = torch.tensor([[0.0, 0.0, -20.0 / 25.0, 0.0, 0.0, 0.0], [0.0] * 6])
    pred = labels + torch.tensor([[0.1, 0, 0, 0, 0, 0], [0.1, 0, 0, 0, 0, 0]])
    w_far, w_near = (2.0 / 22.0) ** 2, 1.0
    assert near._near_weighted_mse(pred, labels).item() == pytest.approx((w_far + w_near) * 0.01 / 6 / (w_far + w_near))
    skewed = labels + torch.tensor([[0.3, 0, 0, 0, 0, 0], [0.1, 0, 0, 0, 0, 0]])  # the far row 3x off
    want = (w_far * 0.09 + w_near * 0.01) / 6 / (w_far + w_near)
    assert near._near_weighted_mse(skewed, labels).item() == pytest.approx(want)
    assert plain.near_mm is None and near.near_mm == 2.0


# ---------------------------------------------------------------- the law
def test_offset_twist_caps_far_is_proportional_near_and_holds_on_a_blank_table():
    cfg = OffsetLawConfig()
    far = offset_twist(np.array([30.0, -40.0, -150.0, 0, 0, 0]), 150.0, cfg)
    assert np.linalg.norm(far[:3]) == pytest.approx(cfg.max_linear_mm_s)  # the cap, direction kept
    aim = np.array([30.0, -40.0, -150.0 - cfg.aim_below_mm])
    assert np.allclose(far[:3] / np.linalg.norm(far[:3]), aim / np.linalg.norm(aim))
    near = offset_twist(np.array([1.0, 0.5, -6.0, 0.0, 0.0, 2.0]), 6.0, cfg)
    assert np.allclose(near, cfg.gain_per_s * np.array([1.0, 0.5, -6.0 - cfg.aim_below_mm, 0.0, 0.0, 0.0]))
    turning_cfg = OffsetLawConfig(angular_gain_per_s=1.5)
    tilted = np.array([1.0, 0.5, -6.0, 4.0, -3.0, 2.0])  # x, y rotations: noise, never in the data
    turning = offset_twist(tilted, 6.0, turning_cfg, yaw=True)
    assert np.allclose(turning[3:], [0.0, 0.0, 3.0])  # the yaw only, for a policy trained with rotation
    assert np.all(offset_twist(tilted, 6.0, turning_cfg)[3:] == 0)  # without rotation in its data: held
    capped = offset_twist(np.array([1.0, 0.5, -6.0, 0.0, 0.0, 40.0]), 6.0, cfg, yaw=True)
    assert capped[5] == pytest.approx(cfg.max_angular_deg_s)  # 3/s x 40 deg = 120 deg/s, capped
    assert np.all(offset_twist(np.zeros(6), 150.0, cfg) == 0)  # blank table seen from 150 mm up: hold still
    assert np.all(offset_twist(np.array([0, 0, -40.0, 0, 0, 0]), 150.0, cfg) == 0)  # 40 of 150 mm: no die
    # near the arrival the gate is off: a zero offset descends at K * aim, through z_a
    assert offset_twist(np.zeros(6), 2.0, cfg)[2] == pytest.approx(-cfg.gain_per_s * cfg.aim_below_mm)
    # the vertical offset is the network's unless FK's is asked for (z_a is known)
    biased = np.array([1.0, 0.5, -2.5, 0.0, 0.0, 0.0])  # the refine net's dz near arrival: too deep
    assert offset_twist(biased, 0.5, cfg)[2] == pytest.approx(-cfg.gain_per_s * (2.5 + cfg.aim_below_mm))
    fk = OffsetLawConfig(z_source="fk")
    assert offset_twist(biased, 0.5, fk)[2] == pytest.approx(-cfg.gain_per_s * (0.5 + cfg.aim_below_mm))
    assert offset_twist(np.zeros(6), 2.0, fk)[2] == pytest.approx(-cfg.gain_per_s * (2.0 + cfg.aim_below_mm))
    no_gate = OffsetLawConfig(presence_fraction=0.0)
    assert offset_twist(np.zeros(6), 150.0, no_gate)[2] < 0


def test_the_speed_floor_lifts_only_slow_twists_direction_kept():
    cfg = OffsetLawConfig(gain_per_s=5.0, min_linear_mm_s=10.0, aim_below_mm=0.1)
    near = offset_twist(np.array([0.3, -0.4, -1.0, 0.0, 0.0, 0.0]), 1.0, cfg)  # K |aim| = 6.04 mm/s
    aim = np.array([0.3, -0.4, -1.1])
    assert np.linalg.norm(near[:3]) == pytest.approx(10.0)
    assert np.allclose(near[:3] / 10.0, aim / np.linalg.norm(aim))
    mid = offset_twist(np.array([3.0, -4.0, -10.0, 0.0, 0.0, 0.0]), 10.0, cfg)  # K |aim| = 56.1 mm/s: unchanged
    assert np.allclose(mid[:3], 5.0 * np.array([3.0, -4.0, -10.1]))
    far = offset_twist(np.array([30.0, -40.0, -150.0, 0, 0, 0]), 150.0, cfg)
    assert np.linalg.norm(far[:3]) == pytest.approx(cfg.max_linear_mm_s)
    assert np.all(offset_twist(np.zeros(6), 150.0, cfg) == 0)  # the gate's hold is not lifted
    assert np.allclose(
        offset_twist(np.array([0.3, -0.4, -1.0, 0, 0, 0]), 1.0, OffsetLawConfig(gain_per_s=5.0, aim_below_mm=0.1))[:3],
        5.0 * aim,
    )
    # one period at the floor never passes the aim: 0.05 mm aside and 0.02 mm above it at 30 Hz
    # (20 mm/s: 0.67 mm a period) moves exactly onto it, the proportional part (K dt < 1) is kept
    last = OffsetLawConfig(gain_per_s=5.0, min_linear_mm_s=20.0, aim_below_mm=0.01)
    step = offset_twist(np.array([0.05, 0.0, -0.01, 0, 0, 0]), 0.01, last, dt_s=1 / 30)[:3] / 30
    assert step == pytest.approx([0.05, 0.0, -0.02])
    assert np.linalg.norm(offset_twist(np.array([0.05, 0.0, -0.01, 0, 0, 0]), 0.01, last)[:3]) == pytest.approx(20.0)
    assert np.allclose(offset_twist(np.array([0.3, -0.4, -1.0, 0, 0, 0]), 1.0, cfg, dt_s=1 / 30), near)
    with pytest.raises(ConfigError, match="min_linear_mm_s"):
        OffsetLawConfig(min_linear_mm_s=-1.0)
    with pytest.raises(ConfigError, match="min_linear_mm_s"):
        OffsetLawConfig(max_linear_mm_s=30.0, min_linear_mm_s=40.0)


@pytest.mark.slow
def test_the_speed_floor_ends_the_descent_at_a_constant_speed_sooner():
    """An oracle direction under fk_height, K = 5/s: with a 10 mm/s floor the last floor/K = 2 mm run at 10 mm/s."""
    die, runs = (248.0, 21.0, 0.0), {}
    for floor in (0.0, 10.0):
        cfg = ControlConfig(
            dt_s=1 / 30,
            direction_law="fk_height",
            offset=OffsetLawConfig(gain_per_s=5.0, aim_below_mm=0.1, min_linear_mm_s=floor),
        )
        with open_rig(SIM) as rig:
            oracle = DirectionOracle(rig, [die[0], die[1], cfg.arrival_z_mm])
            runs[floor] = run_episode(rig, {"coarse": oracle, "refine": oracle}, cfg, start_pose=BASE, die=die)
    for res in runs.values():
        assert res.summary["stop_reason"] == "reached" and res.summary["final_error_mm"] < 0.1
    df = runs[10.0].steps
    cnn = (df["branch"] == "cnn").to_numpy()
    height = df["tcp_z_mm"].to_numpy() - 17.0
    speed = np.linalg.norm(df[["twist_vx_mm_s", "twist_vy_mm_s", "twist_vz_mm_s"]].to_numpy(), axis=1)
    last = cnn & (height < 1.5)  # inside the floor's 2 mm (the line is near vertical here)
    assert last.sum() >= 3 and np.allclose(speed[last][:-1], 10.0, rtol=1e-6)
    # the last period would pass the aim at the floor's speed: it moves onto the aim instead
    assert speed[last][-1] < 10.0 and speed[last][-1] * (1 / 30) == pytest.approx(height[last][-1] + 0.1, rel=0.02)
    above = cnn & (height > 3.0) & (speed < 79.0)
    assert above.sum() >= 5 and (speed[above] > 10.0).all()  # the exponential part is untouched
    # from 2 mm short of the aim (where K e = the floor) the sampled law e <- (1 - K dt) e needs
    # ln(2.1 / 0.1) / rate to cross z_a (0.1 mm short of the aim), the floor 1.9 mm / 10 mm/s
    dt = 1 / 30
    rate = -np.log(1 - 5.0 * dt) / dt
    saved = runs[0.0].summary["time_to_target_s"] - runs[10.0].summary["time_to_target_s"]
    assert saved == pytest.approx(np.log(21.0) / rate - 0.19, abs=1.5 * dt)


def test_a_direction_gives_the_offset_along_its_line_from_the_height():
    u = np.array([3.0, 4.0, -12.0])  # |u| = 13: any norm, the line is what counts
    assert np.allclose(direction_offset(u * 0.37, 12.0, 0.3), [3.0, 4.0, -12.0])
    assert np.allclose(direction_offset(u, 0.0, 0.3), 0.0)  # at z_a nothing is left
    assert direction_offset(np.array([1.0, 0.0, -0.2]), 12.0, 0.3) is None  # too flat: -u_z = 0.196 < 0.3
    assert direction_offset(np.array([0.0, 0.0, 1.0]), 12.0, 0.3) is None  # upwards
    assert direction_offset(np.zeros(3), 12.0, 0.3) is None and direction_offset(np.full(3, np.nan), 12.0, 0.3) is None
    with pytest.raises(ConfigError, match="direction_law"):
        ControlConfig(direction_law="fk")
    with pytest.raises(ConfigError, match="direction_min_descent"):
        ControlConfig(direction_min_descent=0.0)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("dt_s", "oracle_type", "direction_law"),
    [
        (0.05, OffsetOracle, "gains"),  # the thesis's 20 Hz
        (1 / 30, OffsetOracle, "gains"),  # the camera's 30 fps
        (0.05, DirectionOracle, "fk_height"),  # a direction network, its offset from FK's height
    ],
)
def test_proportional_law_converges_exponentially_at_rate_k(dt_s, oracle_type, direction_law):
    cfg = ControlConfig(dt_s=dt_s, direction_law=direction_law)
    die = (262.0, -12.0, 0.0)
    with open_rig(SIM) as rig:
        oracle = oracle_type(rig, [die[0], die[1], cfg.arrival_z_mm])
        res = run_episode(rig, {"coarse": oracle, "refine": oracle}, cfg, start_pose=BASE, die=die)
    s, df = res.summary, res.steps
    assert s["stop_reason"] == "reached" and s["final_error_mm"] < 0.1
    period = s["timing"]["loop_period"]  # the run record's measured loop period (rig clock)
    assert period["median_ms"] == pytest.approx(dt_s * 1e3) and period["p95_ms"] == pytest.approx(dt_s * 1e3)
    assert s["max_joint_speed_ratio"] <= 1.0
    # distance to the aim point (aim_below_mm under the hover pose) against time, below the speed cap
    t = df["t_s"].to_numpy() - df["t_s"].iloc[0]
    tcp = df[["tcp_x_mm", "tcp_y_mm", "tcp_z_mm"]].to_numpy()
    err = np.linalg.norm(tcp - [die[0], die[1], cfg.arrival_z_mm - cfg.offset.aim_below_mm], axis=1)
    speed = np.linalg.norm(df[["twist_vx_mm_s", "twist_vy_mm_s", "twist_vz_mm_s"]].to_numpy(), axis=1)
    capped = speed > 0.99 * cfg.offset.max_linear_mm_s
    assert capped[:10].all()  # far: the schedule's cap
    fit = ~capped & (err > 1.0) & (df["branch"] == "cnn").to_numpy()
    assert fit.sum() >= 20
    rate = -np.polyfit(t[fit], np.log(err[fit]), 1)[0]
    k = cfg.offset.gain_per_s
    assert rate == pytest.approx(k, rel=0.10)
    # and exactly the rate of the sampled law: e_{n+1} = (1 - K dt) e_n
    assert rate == pytest.approx(-np.log(1 - k * cfg.dt_s) / cfg.dt_s, rel=0.02)
    # the path is the straight line to the aim (the collection's MoveLin line), no overshoot below z_a - 3
    assert s["path_length_mm"] == pytest.approx(np.linalg.norm(tcp[0] - tcp[-1]), rel=0.01)
    assert tcp[:, 2].min() > cfg.arrival_z_mm - cfg.safety.z_floor_margin_mm


# ---------------------------------------------------------------- train, export, refuse
@pytest.mark.filterwarnings("ignore::FutureWarning")
def test_offset_head_trains_exports_and_predicts_mm(tiny_train_dataset, tmp_path):
    import mlflow

    from servonet.deploy import Policy, export_policy
    from servonet.training import train

    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    overrides = [o for o in TINY_TRAIN_OVERRIDES if not o.startswith("trainer.max_epochs")]
    cfg = compose_app(
        "train",
        [
            *overrides,
            "trainer.max_epochs=2",
            "model.head=offset",
            f"data.paths=[{tiny_train_dataset}]",
            f"data.cache_dir={tmp_path / 'cache'}",
            f"out_dir={tmp_path / 'run'}",
            f"logger.tracking_uri={uri}",
        ],
    )
    train(cfg)
    record = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert record["meta"]["head"] == "offset" and record["meta"]["arrival_z_mm"] == 17.0
    assert record["val"]["val_offset_error_mm"] > 0  # the restored model's error, mm
    history = mlflow.MlflowClient(uri).get_metric_history(record["mlflow_run_id"], "val_offset_error_mm")
    assert len(history) == 2  # per epoch, beside the direction metrics
    (ckpt,) = (tmp_path / "run" / "checkpoints").glob("best-*.ckpt")
    meta = export_policy(ckpt, tmp_path / "policy", role="coarse", frames=4)
    want = {"kind": "offset", "offset_scale_mm": 100.0, "offset_scale_deg": 10.0, "arrival_z_mm": 17.0, "yaw": False}
    assert meta["head"] == want  # yaw: its data was collected without rotation
    policy = Policy.load(tmp_path / "policy")
    assert policy.head.kind == OFFSET and policy.head.arrival_z_mm == 17.0
    image = np.full((480, 640, 3), 90, np.uint8)
    raw = policy.run(policy.preprocess(image))[0]
    assert np.allclose(policy.predict(image), raw * np.array([100.0] * 3 + [10.0] * 3), rtol=1e-6)


def _offset_copy(tiny_policies, tmp_path, head):
    folder = tmp_path / "offset_coarse"
    shutil.copytree(tiny_policies.coarse, folder)
    meta = json.loads((folder / "policy.json").read_text())
    (folder / "policy.json").write_text(json.dumps({**meta, "head": head}))
    return folder


def test_head_mismatch_is_refused_at_load_naming_the_policy(tiny_policies, tmp_path):
    from servonet.deploy import Policy

    head = {"kind": "offset", "offset_scale_mm": 100.0, "offset_scale_deg": 10.0, "arrival_z_mm": 20.0}
    folder = _offset_copy(tiny_policies, tmp_path, head)
    pair = {"coarse": Policy.load(tiny_policies.coarse), "refine": Policy.load(folder)}
    # an offset head servoes to its data's z_a: another control.arrival_z_mm cannot end its law
    with pytest.raises(PolicyError, match=rf"refine policy \({folder}/policy.json.*z_a = 20 mm.*arrival_z_mm = 17"):
        ServoController(pair, ControlConfig())
    controller = ServoController(pair, ControlConfig(arrival_z_mm=20.0))  # matching: a direction coarse, offset refine
    assert controller.policies.refine.head.kind == OFFSET and controller.policies.coarse.head.kind == "direction"
    # a malformed head is refused by the runtime, naming the file
    for bad in ({"kind": "yaw"}, {"kind": "offset", "offset_scale_mm": 100.0}):
        broken = _offset_copy(tiny_policies, tmp_path / bad["kind"] / str(len(bad)), bad)
        with pytest.raises(PolicyError, match=rf"{broken}/policy.json"):
            Policy.load(broken)


def test_servo_app_refuses_the_mismatch_before_the_rig_opens(tiny_policies, tmp_path):
    from servonet.apps.servo import servo

    head = {"kind": "offset", "offset_scale_mm": 100.0, "offset_scale_deg": 10.0, "arrival_z_mm": 20.0}
    folder = _offset_copy(tiny_policies, tmp_path, head)
    cfg = compose_app("servo", [f"policy.coarse={folder}", f"out={tmp_path / 'rec'}", "die=[255,0,0]"])
    with pytest.raises(PolicyError, match="offset head that servoes to z_a = 20 mm"):
        servo(cfg)
