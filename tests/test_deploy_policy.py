"""Export and the onnxruntime policy runtime: parity, metadata, validation, registry."""

import json
import shutil

import cv2
import numpy as np
import onnx
import pytest
import torch

from servonet.deploy import Policy, dataset_frames, export_policy, load_network, model_requirements, register_policy
from servonet.errors import ExportError, PolicyError

pytestmark = pytest.mark.slow  # every test here uses a heavy fixture (the fast lane skips the module)


def test_export_writes_checked_onnx_torchscript_and_metadata(tiny_policies):
    folder = tiny_policies.coarse
    model = onnx.load(str(folder / "model.onnx"))
    onnx.checker.check_model(model, full_check=True)
    assert max(o.version for o in model.opset_import if o.domain in ("", "ai.onnx")) >= 17
    assert model.graph.input[0].type.tensor_type.shape.dim[0].dim_param  # dynamic batch
    meta = json.loads((folder / "policy.json").read_text())
    assert meta["input_hw"] == [48, 64] and meta["frame_hw"] == [480, 640]
    assert meta["channel_order"] == "RGB" and meta["layout"] == "NCHW"
    assert meta["scale"] == pytest.approx(1 / 255)
    assert meta["role"] == "coarse" and meta["training"]["dataset_hash"] == "tiny0"
    assert meta["training"]["val_metrics"] == {"val_mae": 0.5}
    assert meta["servonet_version"]
    diffs = meta["parity"]["max_abs_diff"]
    assert meta["parity"]["frames"] == 6
    assert max(diffs.values()) <= 1e-4


@pytest.mark.filterwarnings("ignore::FutureWarning")  # torch.jit.load is deprecated upstream
def test_parity_recomputed_independently_on_dataset_frames(tiny_policies, tiny_coarse_dataset):
    folder = tiny_policies.refine
    policy = Policy.load(folder)
    net, _hp = load_network(tiny_policies.checkpoints["refine"])
    ts = torch.jit.load(str(folder / "model.ts"))
    for img in dataset_frames(tiny_coarse_dataset, 4):
        # second implementation of the preprocessing contract: area resize, /255, NCHW
        x = cv2.resize(img, (64, 48), interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0
        x = torch.from_numpy(x.transpose(2, 0, 1)[None].copy())
        with torch.no_grad():
            ref = net(x).numpy()[0]
            ref_ts = ts(x).numpy()[0]
        assert np.abs(policy.predict(img) - ref).max() <= 1e-4
        assert np.abs(ref_ts - ref).max() <= 1e-4
    # the batch dimension is dynamic in the ONNX graph
    batch = np.concatenate([policy.preprocess(img) for img in dataset_frames(tiny_coarse_dataset, 3)])
    assert policy.run(batch).shape == (3, 6)


def test_parity_failure_is_an_export_error(tiny_policies, tiny_coarse_dataset, tmp_path):
    with pytest.raises(ExportError, match="parity"):
        export_policy(
            tiny_policies.checkpoints["coarse"],
            tmp_path / "p",
            role="coarse",
            dataset=tiny_coarse_dataset,
            frames=2,
            tolerance=-1.0,
        )


def test_export_errors_name_the_problem(tmp_path, tiny_coarse_dataset):
    with pytest.raises(ExportError, match="no such file"):
        export_policy(tmp_path / "missing.ckpt", tmp_path / "o", dataset=tiny_coarse_dataset)
    bad = tmp_path / "bad.ckpt"
    torch.save({"state_dict": {}, "hyper_parameters": {}}, bad)
    with pytest.raises(ExportError, match="hyper_parameters"):
        export_policy(bad, tmp_path / "o", dataset=tiny_coarse_dataset)


def test_camera_mismatch_is_a_policy_error(tiny_policies):
    policy = Policy.load(tiny_policies.coarse)
    policy.check_camera((480, 640))
    with pytest.raises(PolicyError, match="1280x720"):
        policy.check_camera((720, 1280))
    with pytest.raises(PolicyError, match="uint8"):
        policy.predict(np.zeros((480, 640, 3), np.float32))


def test_tampered_metadata_is_refused(tiny_policies, tmp_path):
    folder = tmp_path / "p"
    shutil.copytree(tiny_policies.coarse, folder)
    meta = json.loads((folder / "policy.json").read_text())
    meta["input_hw"] = [96, 128]  # disagrees with the graph
    (folder / "policy.json").write_text(json.dumps(meta))
    with pytest.raises(PolicyError, match="input shape"):
        Policy.load(folder)
    meta["input_hw"], meta["channel_order"] = [48, 64], "BGR"
    (folder / "policy.json").write_text(json.dumps(meta))
    with pytest.raises(PolicyError, match="RGB"):
        Policy.load(folder)
    (folder / "policy.json").unlink()
    with pytest.raises(PolicyError, match="missing"):
        Policy.load(folder)
    with pytest.raises(PolicyError, match="no such folder"):
        Policy.load(tmp_path / "nowhere")


def test_registry_round_trip(tiny_policies, tmp_path, deploy_mlflow_uri):
    import mlflow
    from mlflow import MlflowClient

    uri = deploy_mlflow_uri
    reg = register_policy(tiny_policies.refine, "refine", "test", uri, "servonet-export-test")
    assert (
        reg["name"] == "servonet-refine" and reg["version"] >= 1 and reg["alias_uri"] == "models:/servonet-refine@test"
    )
    client = MlflowClient(uri, registry_uri=uri)
    assert client.get_model_version_by_alias("servonet-refine", "test").version == reg["version"]
    run = client.get_run(reg["run_id"])  # no training run in this store: an export run holds the model
    assert run.data.tags["servonet.app"] == "export" and run.data.tags["servonet.role"] == "refine"
    assert client.get_experiment(run.info.experiment_id).tags["mlflow.experimentKind"] == "custom_model_development"
    model = client.get_logged_model(reg["model_id"])
    assert model.source_run_id == reg["run_id"] and model.tags["servonet.role"] == "refine"
    assert {m.key: m.value for m in model.metrics} == {"best_val_mae": 0.5}  # the training record's metrics
    (ds,) = run.inputs.dataset_inputs  # the dataset the policy was checked on (no training paths recorded)
    assert (
        ds.dataset.digest
        == json.loads((tiny_policies.refine / "policy.json").read_text())["training"].get("dataset_hash")
        or ds.dataset.source_type == "local"
    )
    policy = Policy.load("models:/servonet-refine@test", cache_dir=tmp_path / "dl", tracking_uri=uri)
    assert (policy.folder / "MLmodel").is_file() and (policy.folder / "extra_files" / "policy.json").is_file()
    # the pinned requirements are those MLflow writes when it infers them itself (its oracle, ~4 s):
    # what loading the model imports, the onnx flavour's defaults and mlflow
    from mlflow.utils.requirements_utils import _infer_requirements

    inferred = {*_infer_requirements(str(policy.folder), "onnx"), *mlflow.onnx.get_default_pip_requirements()}
    expected = sorted(inferred | {f"mlflow=={mlflow.__version__}"})
    assert (policy.folder / "requirements.txt").read_text().split() == expected == model_requirements()
    assert policy.registered.version == reg["version"] and policy.registered.run_id == reg["run_id"]
    assert Policy.load(f"models:/servonet-refine/{reg['version']}", cache_dir=tmp_path / "v", tracking_uri=uri).role
    with pytest.raises(PolicyError, match="registry") as err:
        Policy.load("models:/servonet-refine@nope", cache_dir=tmp_path / "dl2", tracking_uri=uri)
    assert "servonet-refine" in str(err.value)  # names what is registered there
    missing = tmp_path / "nowhere" / "mlflow.db"
    with pytest.raises(PolicyError, match="no MLflow store"):
        Policy.load("models:/servonet-refine@test", tracking_uri=f"sqlite:///{missing}")
    assert not missing.parent.exists()  # nothing created at a wrong store
    local = Policy.load(tiny_policies.refine)
    img = np.random.default_rng(0).integers(0, 255, (480, 640, 3), dtype=np.uint8)
    assert policy.role == "refine"
    np.testing.assert_array_equal(policy.predict(img), local.predict(img))
    # the same URI through MLflow's own loader: signature and the pyfunc flavor of the onnx graph
    mlflow.set_tracking_uri(uri)
    mlflow.set_registry_uri(uri)
    pyfunc = mlflow.pyfunc.load_model("models:/servonet-refine@test")
    sig = pyfunc.metadata.signature
    assert sig.inputs.inputs[0].shape == (-1, 3, 48, 64) and sig.outputs.inputs[0].shape == (-1, 6)
    x = local.preprocess(img)
    out = pyfunc.predict({"images": x})["twist"]
    np.testing.assert_allclose(out[0], local.predict(img), atol=1e-6)
    example = pyfunc.metadata.load_input_example(str(policy.folder))
    example = example.get("images", example.get("inputs")) if isinstance(example, dict) else example
    assert example.shape == (1, 3, 48, 64) and example.min() >= 0.0 and example.max() <= 1.0 and example.std() > 0


def test_export_cli(tiny_policies, tiny_coarse_dataset, tmp_path, monkeypatch, capsys):
    import sys

    from servonet.cli import export as cli

    out = tmp_path / "cli_policy"
    monkeypatch.setattr(
        sys,
        "argv",
        [
            "servonet-export",
            f"checkpoint={tiny_policies.checkpoints['coarse']}",
            f"out={out}",
            f"parity.dataset={tiny_coarse_dataset}",
            "parity.frames=2",
            f"hydra.run.dir={tmp_path / 'hydra'}",
            "log_model=false",
            "reference_view.min_frames=3",  # the tiny 2 x 2 scan passes each reference height in 3-6 frames
        ],
    )
    cli.main()
    printed = capsys.readouterr().out
    assert "parity on 2 frames" in printed and str(out) in printed
    meta = json.loads((out / "policy.json").read_text())
    assert meta["role"] == "coarse"  # from the training record's kind
    assert max(meta["parity"]["max_abs_diff"].values()) <= 1e-4
    # the goal view of the nominal mount: the lens sits on the TCP's axis, so the die under the TCP is
    # at the image centre (319.5, 239.5) at every height; the die shrinks as the TCP rises
    view = meta["reference_view"]
    assert view["heights_mm"] == [17.0, 25.0, 33.0] and min(view["count"]) >= 3
    assert np.allclose(view["u_px"], 319.5, atol=1.5) and np.allclose(view["v_px"], 239.5, atol=1.5)
    assert view["area_px"][0] > view["area_px"][1] > view["area_px"][2]
    # the image Jacobian (control.image_xy): the sim's camera maps base y to u and x to v, ~14.1 px/mm
    # at 16 mm above z_a (central differences of sim renders, tests/test_image_xy.py), ~1/depth lower
    jac = np.asarray(view["jacobian_px_mm"])
    assert jac.shape == (3, 2, 2)
    assert np.allclose(jac[2], [[0.0, 14.1], [14.1, 0.0]], atol=0.15 * 14.1)
    assert jac[0, 0, 1] / jac[2, 0, 1] == pytest.approx(np.sqrt(view["area_px"][0] / view["area_px"][2]))


@pytest.mark.slow
def test_trained_checkpoint_exports_with_its_run_and_registers_on_it(tiny_checkpoint, tmp_path):
    out = tmp_path / "trained"
    meta = export_policy(tiny_checkpoint.path, out, frames=4)  # role, dataset and run from the run folder
    assert meta["role"] == "coarse"
    assert meta["training"]["run_id"] == tiny_checkpoint.run_id
    assert meta["parity"]["dataset"] == str(tiny_checkpoint.dataset_dir)
    assert meta["training"]["val_metrics"]["val_loss"] == pytest.approx(tiny_checkpoint.val_loss, rel=1e-6)
    reg = register_policy(out, "coarse", "champion", tiny_checkpoint.tracking_uri, "unused", meta["training"]["run_id"])
    assert reg["run_id"] == tiny_checkpoint.run_id  # the model is logged in the training run
    from mlflow import MlflowClient

    client = MlflowClient(tiny_checkpoint.tracking_uri)
    model = client.get_logged_model(reg["model_id"])
    assert model.source_run_id == tiny_checkpoint.run_id
    metrics = {m.key: m for m in model.metrics}
    assert metrics["best_val_loss"].value == pytest.approx(tiny_checkpoint.val_loss, rel=1e-6)
    (ds,) = client.get_run(tiny_checkpoint.run_id).inputs.dataset_inputs  # logged by training, reused by the model
    assert metrics["best_val_loss"].dataset_digest == ds.dataset.digest
    assert ds.dataset.source_type == "local" and str(tiny_checkpoint.dataset_dir) in ds.dataset.source
