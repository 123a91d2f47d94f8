"""Checkpoint -> policy folder: ``model.onnx``, ``model.ts``, ``policy.json``.

The network is rebuilt from the checkpoint's hyper-parameters
(:class:`servonet.models.VelocityCNN`), exported to ONNX (torch.export based
exporter, dynamic batch, ``onnx.checker`` full check) and TorchScript, and
checked on real dataset frames, preprocessed by the runtime's own
:meth:`Policy.preprocess`: PyTorch vs onnxruntime vs TorchScript, max abs
difference within the tolerance, printed and stored in policy.json.
"""

from __future__ import annotations

import datetime as _dt
import json
import logging
import warnings
from pathlib import Path

import numpy as np
import torch

import servonet
from servonet.data import decode_png
from servonet.deploy.checkpoint import load_network, training_record
from servonet.deploy.config import PresenceConfig
from servonet.deploy.files import ONNX_FILE, POLICY_FILE, POLICY_FORMAT, TORCHSCRIPT_FILE
from servonet.deploy.policy import ROLES, Policy
from servonet.deploy.presence import PresenceGate, measure_presence
from servonet.errors import ExportError
from servonet.heads import OFFSET, HeadSpec, split_model
from servonet.models import VelocityCNN
from servonet.vision.reference import ReferenceViewConfig, reference_view

__all__ = [
    "dataset_frames",
    "export_onnx",
    "export_torchscript",
    "policy_metadata",
    "export_policy",
    "INPUT_NAME",
    "OUTPUT_NAME",
]

INPUT_NAME = "images"
OUTPUT_NAME = "twist"
_MIN_OPSET = 17


def dataset_frames(dataset: str | Path, n: int) -> list[np.ndarray]:
    """``n`` frames evenly spread over a dataset folder's ``frames/*.png`` (RGB uint8)."""
    files = sorted((Path(dataset) / "frames").glob("*.png"))
    if not files:
        raise ExportError(f"parity.dataset={dataset}: no frames/*.png; give a dataset folder with frames")
    picks = np.unique(np.linspace(0, len(files) - 1, num=min(n, len(files))).round().astype(int))
    return [decode_png(files[i].read_bytes(), str(files[i])) for i in picks]


def export_onnx(net: VelocityCNN, example: torch.Tensor, path: Path, opset: int) -> None:
    """Exports ``net`` to ONNX with a dynamic batch and runs the full checker.

    Args:
        net: eval-mode network.
        example: (B >= 2, 3, H, W) example input.
        path: output ``.onnx`` (one file, no external data).
        opset: ONNX opset.
    """
    import onnx

    for name in ("onnxscript", "onnx_ir"):  # their INFO-level pass logs drown the parity report
        logging.getLogger(name).setLevel(logging.WARNING)
    batch = torch.export.Dim("batch", min=1, max=1024)
    torch.onnx.export(
        net,
        (example,),
        str(path),
        opset_version=opset,
        input_names=[INPUT_NAME],
        output_names=[OUTPUT_NAME],
        dynamic_shapes=({0: batch},),
        dynamo=True,
        external_data=False,
        verbose=False,
    )
    model = onnx.load(str(path))
    onnx.checker.check_model(model, full_check=True)
    dims = [d.dim_param or d.dim_value for d in model.graph.input[0].type.tensor_type.shape.dim]
    if not isinstance(dims[0], str):
        raise ExportError(f"{path}: batch dimension is fixed ({dims}), expected dynamic")


def export_torchscript(net: VelocityCNN, example: torch.Tensor, path: Path) -> None:
    """Traces ``net`` on ``example`` and saves the TorchScript module to ``path``."""
    with warnings.catch_warnings():  # torch.jit is deprecated upstream; the .ts is still asked for
        warnings.simplefilter("ignore", DeprecationWarning)
        warnings.simplefilter("ignore", FutureWarning)
        traced = torch.jit.trace(net, example)
    traced.save(str(path))


def policy_metadata(
    role: str,
    input_hw: tuple[int, int],
    frame_hw: tuple[int, int],
    model: dict,
    head: HeadSpec,
    opset: int,
    training: dict,
) -> dict:
    """The policy.json contents (the preprocessing contract, the head and the provenance).

    Args:
        role: ``coarse`` | ``refine``.
        head: what the outputs mean (:mod:`servonet.heads`; the offset head with its scales and z_a).
        input_hw: network input ``(H, W)`` px.
        frame_hw: camera frame size the network was trained on ``(H, W)`` px.
        model: the architecture (checkpoint ``hyper_parameters["model"]``).
        opset: ONNX opset of ``model.onnx``.
        training: ``run_id``, ``dataset_hash``, ``dataset_kind``, ``dataset_paths``, ``checkpoint``, ``val_metrics``.
    """
    return {
        "format": POLICY_FORMAT,
        "role": role,
        "input_hw": [int(input_hw[0]), int(input_hw[1])],
        "frame_hw": [int(frame_hw[0]), int(frame_hw[1])],
        "channel_order": "RGB",
        "scale": 1.0 / 255.0,
        "layout": "NCHW",
        "dtype": "float32",
        "resize": "servonet.data.preprocess_image (cv2 INTER_AREA when shrinking)",
        "input_name": INPUT_NAME,
        "output_name": OUTPUT_NAME,
        "output": head.output_meaning,
        "head": head.as_dict(),
        "opset": opset,
        "model": model,
        "training": training,
        "servonet_version": servonet.__version__,
        "torch_version": torch.__version__,
        "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    }


def _presence_line(gate: PresenceGate) -> str:
    if gate.blank_max is None:
        return "presence gate: no blank frames in the data, not measured (control.presence_threshold applies)"
    head = f"presence gate: blank max {gate.blank_max:.3f} over {gate.n_blank} frames, "
    head += f"die q{gate.die_quantile:g} {gate.die_q:.3f} over {gate.n_die}"
    if gate.threshold is None:
        return head + ": they overlap, no gate stored (control.presence_threshold applies)"
    return head + f" -> threshold {gate.threshold:.3f}"


def export_policy(
    checkpoint: str | Path,
    out: str | Path,
    *,
    role: str | None = None,
    run_id: str | None = None,
    dataset: str | Path | None = None,
    frames: int = 16,
    tolerance: float = 1e-4,
    opset: int = 18,
    threads: int = 1,
    presence: PresenceConfig | None = None,
    reference: ReferenceViewConfig | None = None,
) -> dict:
    """Exports a checkpoint to a policy folder, checks parity and measures the presence gate.

    Args:
        checkpoint: VelocityRegressor ``.ckpt``.
        out: output folder (created).
        role: ``coarse`` | ``refine``; None = the training dataset's ``kind``.
        run_id: training run id; None = from the training record.
        dataset: dataset folder for the parity frames; None = the training run's first data path.
        frames: number of parity frames.
        tolerance: largest accepted max-abs output difference.
        opset: ONNX opset (>= 17).
        threads: onnxruntime threads.
        presence: measure the "no target, no motion" gate on the training datasets
            (``dataset`` when given) into policy.json ``presence``; None = not measured. Not
            for an offset head: its gate compares the predicted descent with FK (``control.offset``).
        reference: measure the die's goal view on the same datasets as ``presence`` into policy.json
            ``reference_view`` (for the mount calibration, :mod:`servonet.vision.reference`);
            None or ``enabled=false``: none.

    Returns:
        The policy.json contents.

    Raises:
        ExportError: bad arguments, a failed export or checker, or parity beyond the tolerance.
    """
    if opset < _MIN_OPSET:
        raise ExportError(f"opset={opset}: need >= {_MIN_OPSET}")
    net, hp = load_network(checkpoint)
    rec = training_record(checkpoint)
    role = role or rec["kind"]
    if role not in ROLES:
        raise ExportError(f"role={role!r}: give role=coarse|refine (the training record has kind={rec['kind']!r})")
    explicit_dataset = dataset is not None
    dataset = dataset or (rec["dataset_paths"][0] if rec["dataset_paths"] else None)
    if dataset is None:
        raise ExportError(
            f"checkpoint={checkpoint}: no training dataset recorded; give parity.dataset=<dataset folder>"
        )
    images = dataset_frames(dataset, frames)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    h, w = (int(v) for v in hp["input_hw"])
    example = torch.zeros(2, 3, h, w)
    training = {
        "run_id": run_id or rec["run_id"],
        "dataset_hash": rec["dataset_hash"],
        "dataset_kind": rec["kind"],
        "dataset_paths": [str(Path(p).resolve()) for p in rec["dataset_paths"]],
        "checkpoint": str(Path(checkpoint).resolve()),
        "val_metrics": rec["val_metrics"],
    }
    run_dir = Path(checkpoint).resolve().parent.parent
    head = split_model(hp["model"])[1].exported(rec["arrival_z_mm"], run_dir, yaw=rec["yaw"])
    meta = policy_metadata(role, (h, w), images[0].shape[:2], hp["model"], head, opset, training)
    measured_on = [dataset] if explicit_dataset else rec["dataset_paths"] or [dataset]  # presence, reference view
    if reference is not None and reference.enabled:
        try:
            view = reference_view(measured_on, reference)
            meta["reference_view"] = view.as_dict()
            print(view.describe())
        except ExportError as exc:
            if reference.required:
                raise
            print(f"no reference view (the mount calibration will refuse this policy): {exc}")
    try:
        export_onnx(net, example, out / ONNX_FILE, opset)
        export_torchscript(net, example, out / TORCHSCRIPT_FILE)
    except ExportError:
        raise
    except Exception as exc:
        raise ExportError(f"exporting {checkpoint} to {out} failed: {exc}") from exc
    (out / POLICY_FILE).write_text(json.dumps(meta, indent=2))
    policy = Policy.load(out, threads=threads)
    batch = np.concatenate([policy.preprocess(img) for img in images])
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        ref = net(torch.from_numpy(batch)).numpy()
        ts = torch.jit.load(str(out / TORCHSCRIPT_FILE))(torch.from_numpy(batch)).numpy()
    ort_out = policy.run(batch)
    single = policy.head.to_target(np.stack([policy.predict(img) for img in images[:2]]))  # network units
    diffs = {
        "onnxruntime": float(np.abs(ort_out - ref).max()),
        "torchscript": float(np.abs(ts - ref).max()),
        "onnxruntime_single_frame": float(np.abs(single - ref[: len(single)]).max()),
    }
    meta["parity"] = {
        "frames": len(images),
        "dataset": str(dataset),
        "tolerance": tolerance,
        "max_abs_diff": diffs,
        "output_abs_max": float(np.abs(ref).max()),
    }
    if presence is not None and presence.enabled and head.kind == OFFSET:
        print("presence gate: an offset head, whose gate is control.offset's (predicted descent vs FK height)")
    elif presence is not None and presence.enabled:
        gate = measure_presence(
            lambda image: float(np.linalg.norm(policy.predict(image)[:3])),
            measured_on,
            presence.frames,
            presence.die_above_z_mm if role == "coarse" else -np.inf,
            presence.die_quantile,
            presence.seed,
        )
        meta["presence"] = gate.as_dict()
        print(_presence_line(gate))
    (out / POLICY_FILE).write_text(json.dumps(meta, indent=2))
    print(
        f"parity on {len(images)} frames of {dataset}: max |torch - onnxruntime| = {diffs['onnxruntime']:.2e}, "
        f"max |torch - torchscript| = {diffs['torchscript']:.2e} (tolerance {tolerance:.0e})"
    )
    worst = max(diffs.values())
    if not worst <= tolerance:
        raise ExportError(f"{out}: parity {diffs} exceeds tolerance {tolerance}; the export is not trustworthy")
    return meta
