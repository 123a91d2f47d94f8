#!/usr/bin/env python
"""Control-step latency of the coarse and refine networks: PyTorch eager vs onnxruntime (+ int8).

One control step = ``ServoController.tick`` on a real 640x480 sim endoscope
frame: resize to the network input (240x320 by default, ``--input-hw``) with
``servonet.data.preprocess_image`` and /255, the network, renormalize + gains,
DLS on the unit-consistent Jacobian, the safety supervisor and the EMA. Backends, timed round-robin in the same run (the
machine is shared: medians and ratios against PyTorch eager measured alongside):

- ``torch``: eager PyTorch (``torch.inference_mode``), ``--threads`` intra-op threads;
- ``onnxruntime``: the exported fp32 ``model.onnx`` through :class:`servonet.deploy.Policy`;
- ``ort-int8-dynamic``: ``onnxruntime.quantization.quantize_dynamic`` (int8 weights);
- ``ort-int8-static``: ``quantize_static`` (QDQ, per-channel int8, calibrated on 24 sim frames from
  z = 190 to 20 mm; the final 6-output layer kept in fp32).

A quantized model is accepted only if on held-out frames its outputs stay
within the stated tolerance of the fp32 model: linear directions (after
renormalize) within ``--tol-angle-deg`` and raw outputs within ``--tol-abs``.
Weights: ``--ckpt-coarse/--ckpt-refine`` (trained checkpoints), else the
architectures of ``conf/model/{coarse,refine}.yaml`` with random weights
(latency depends on the architecture only; the accuracy check is then a
check on a random function and is reported as such).

    MUJOCO_GL=egl .venv/bin/python scripts/bench_latency.py --iters 60 --threads 1
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, cast

import numpy as np
import torch
from omegaconf import OmegaConf

from servonet.conf import CONF_DIR
from servonet.control import ControlConfig, SectionTimer, ServoController
from servonet.deploy import Policy, export_onnx, load_network, policy_metadata
from servonet.deploy.files import ONNX_FILE, POLICY_FILE
from servonet.devices import Frame
from servonet.heads import HeadSpec
from servonet.kinematics import inverse_kinematics
from servonet.models import VelocityCNN
from servonet.twist import normalize_twist


def sim_frames(n: int) -> list[np.ndarray]:
    """Endoscope frames of the die from heights 190 -> 20 mm and a few xy offsets."""
    from servonet.sim import SimWorld, WorldConfig

    world = SimWorld(WorldConfig())
    world.place_die(255.0, 0.0, 0.0)
    rng = np.random.default_rng(0)
    q = np.zeros(6)
    frames = []
    for z in np.linspace(190.0, 20.0, n):
        pose = np.array([255.0 + rng.uniform(-10, 10), rng.uniform(-30, 30), z, 0.0, 90.0, 0.0])
        q = inverse_kinematics(pose, q)
        world.set_joints(q)
        frames.append(world.render_endoscope())
    world.close()
    return frames


def network(role: str, ckpt: str | None, input_hw: tuple[int, int]) -> VelocityCNN:
    """The network of ``role``: loaded from ``ckpt``, else freshly initialised at ``input_hw``."""
    if ckpt:
        net, hp = load_network(ckpt)
        if tuple(hp["input_hw"]) != input_hw:
            raise SystemExit(f"{ckpt}: input_hw {hp['input_hw']}, the benchmark runs {list(input_hw)} (--input-hw)")
        return net
    torch.manual_seed(0)
    arch = cast(dict[str, Any], OmegaConf.to_container(OmegaConf.load(CONF_DIR / "model" / f"{role}.yaml")))
    arch.pop("defaults", None)
    return VelocityCNN(**arch, input_hw=input_hw).eval()


def export_folder(net: VelocityCNN, role: str, folder: Path, input_hw: tuple[int, int]) -> None:
    """Writes ``net`` as an ONNX policy folder (model.onnx + policy.json) into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    export_onnx(net, torch.zeros(2, 3, *input_hw), folder / ONNX_FILE, 18)
    model = {"conv_filters": [m.out_channels for m in net.features if isinstance(m, torch.nn.Conv2d)]}
    meta = policy_metadata(role, input_hw, (480, 640), model, HeadSpec(), 18, {"run_id": None})
    (folder / POLICY_FILE).write_text(json.dumps(meta))


class TorchEager:
    """PyTorch eager predictor with the runtime's own preprocessing."""

    def __init__(self, net: VelocityCNN, preprocess: Callable[[np.ndarray], np.ndarray]):
        self.net, self.preprocess = net, preprocess

    def predict(self, image: np.ndarray) -> np.ndarray:
        """(6,) velocity for one RGB uint8 frame."""
        with torch.inference_mode():
            return self.net(torch.from_numpy(self.preprocess(image)))[0].numpy().astype(np.float64)


class FrameReader:
    """Feeds calibration frames to ``quantize_static``."""

    def __init__(self, batches: list[np.ndarray], name: str):
        self._it = iter([{name: b} for b in batches])

    def get_next(self):
        """The next ``{input name: batch}``, None when done (onnxruntime's CalibrationDataReader)."""
        return next(self._it, None)


def quantized(folder: Path, kind: str, calib: list[np.ndarray], preprocess: Callable[[np.ndarray], np.ndarray]) -> Path:
    """A copy of the policy ``folder`` with its ONNX model quantized (``kind``: int8-dynamic or int8-static)."""
    from onnxruntime.quantization import QuantFormat, QuantType, quantize_dynamic, quantize_static
    from onnxruntime.quantization.shape_inference import quant_pre_process

    out = folder.parent / f"{folder.name}-{kind}"
    out.mkdir(exist_ok=True)
    (out / POLICY_FILE).write_text((folder / POLICY_FILE).read_text())
    pre = out / "pre.onnx"
    quant_pre_process(str(folder / ONNX_FILE), str(pre))
    if kind == "int8-dynamic":
        quantize_dynamic(str(pre), str(out / ONNX_FILE), weight_type=QuantType.QInt8)
    else:
        import onnx

        # the 6-output layer stays fp32: it costs nothing and carries the direction the controller uses
        head = [n.name for n in onnx.load(str(pre)).graph.node if n.op_type in ("Gemm", "MatMul")][-1:]
        reader = FrameReader([preprocess(f) for f in calib], "images")
        quantize_static(
            str(pre),
            str(out / ONNX_FILE),
            reader,
            quant_format=QuantFormat.QDQ,
            per_channel=True,
            activation_type=QuantType.QInt8,
            weight_type=QuantType.QInt8,
            nodes_to_exclude=head,
        )
    pre.unlink()
    return out


def accuracy(candidate: Policy, reference: Policy, frames: list[np.ndarray], cfg: ControlConfig) -> dict:
    """Max raw |diff| and max angle between renormalized linear directions, deg."""
    diffs, angles = [], []
    for f in frames:
        a, b = candidate.predict(f), reference.predict(f)
        diffs.append(float(np.abs(a - b).max()))
        la = normalize_twist(a, cfg.eta_linear, cfg.eta_angular)[:3]
        lb = normalize_twist(b, cfg.eta_linear, cfg.eta_angular)[:3]
        if np.any(la) and np.any(lb):
            angles.append(float(np.degrees(np.arccos(np.clip(la @ lb, -1.0, 1.0)))))
        elif np.any(la) != np.any(lb):
            angles.append(180.0)
    return {"max_abs": max(diffs), "max_angle_deg": max(angles) if angles else 0.0}


def main() -> None:
    """Parses the command line, runs the measurement and prints (writes) its results."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iters", type=int, default=60, help="timed control steps per backend")
    ap.add_argument("--warmup", type=int, default=5)
    ap.add_argument("--threads", type=int, default=1, help="torch / onnxruntime intra-op threads")
    ap.add_argument("--roles", nargs="+", default=["coarse", "refine"])
    ap.add_argument(
        "--input-hw",
        nargs=2,
        type=int,
        default=[240, 320],
        metavar=("H", "W"),
        help="network input (the thesis's 240x320; frames stay 640x480)",
    )
    ap.add_argument("--ckpt-coarse")
    ap.add_argument("--ckpt-refine")
    ap.add_argument("--no-int8", action="store_true")
    ap.add_argument("--tol-angle-deg", type=float, default=3.0)
    ap.add_argument("--tol-abs", type=float, default=0.05)
    ap.add_argument("--json", type=Path, help="write the results here")
    args = ap.parse_args()
    input_hw = (args.input_hw[0], args.input_hw[1])
    torch.set_num_threads(args.threads)
    cfg = ControlConfig(ort_threads=args.threads)
    frames = sim_frames(48)
    calib, held_out = frames[::2], frames[1::2]  # 24 calibration frames, 24 interleaved held-out frames
    q = inverse_kinematics(np.array([255.0, 0.0, 120.0, 0.0, 90.0, 0.0]), np.zeros(6))
    results: dict = {
        "threads": args.threads,
        "iters": args.iters,
        "torch": torch.__version__,
        "input_hw": list(input_hw),
        "load_avg_start": list(os.getloadavg()),
        "tolerance": {"angle_deg": args.tol_angle_deg, "abs": args.tol_abs},
        "roles": {},
    }
    tmp = Path(tempfile.mkdtemp(prefix="bench-latency-"))
    for role in args.roles:
        ckpt = getattr(args, f"ckpt_{role}")
        net = network(role, ckpt, input_hw)
        folder = tmp / role
        export_folder(net, role, folder, input_hw)
        fp32 = Policy.load(folder, threads=args.threads)
        backends = {"torch": TorchEager(net, fp32.preprocess), "onnxruntime": fp32}
        checks = {}
        if not args.no_int8:
            for kind in ("int8-dynamic", "int8-static"):
                try:
                    pol = Policy.load(quantized(folder, kind, calib, fp32.preprocess), threads=args.threads)
                except Exception as exc:  # noqa: BLE001 - report a quantizer/runtime failure and go on
                    checks[kind] = {"error": str(exc)[:300], "accepted": False}
                    continue
                acc = accuracy(pol, fp32, held_out, cfg)
                acc["accepted"] = acc["max_angle_deg"] <= args.tol_angle_deg and acc["max_abs"] <= args.tol_abs
                checks[kind] = acc
                backends[f"ort-{kind}"] = pol  # timed either way; "accepted" says whether it may be used
        ctls = {name: ServoController({"coarse": p, "refine": p}, cfg) for name, p in backends.items()}
        timers = {name: SectionTimer(cfg.dt_s) for name in backends}
        step_ms: dict[str, list[float]] = {name: [] for name in backends}
        for i in range(args.warmup + args.iters):
            for name, ctl in ctls.items():  # round-robin: the same load for every backend
                img = held_out[i % len(held_out)]
                t0 = time.perf_counter()
                ctl.tick(q, Frame(img, 0.0, i), None, 0.0, timers[name])
                dt = (time.perf_counter() - t0) * 1e3
                timers[name].end_tick()
                if i >= args.warmup:
                    step_ms[name].append(dt)
        rows = {}
        for name in backends:
            inf = np.asarray(timers[name].samples["inference"][args.warmup :]) * 1e3
            st = np.asarray(step_ms[name])
            rows[name] = {
                "step_p50_ms": float(np.percentile(st, 50)),
                "step_p99_ms": float(np.percentile(st, 99)),
                "inference_p50_ms": float(np.percentile(inf, 50)),
                "inference_p99_ms": float(np.percentile(inf, 99)),
            }
        base = rows["torch"]
        for r in rows.values():
            r["speedup_p50_vs_torch"] = base["step_p50_ms"] / r["step_p50_ms"]
            r["speedup_p99_vs_torch"] = base["step_p99_ms"] / r["step_p99_ms"]
        results["roles"][role] = {
            "weights": ckpt or "random (conf/model architecture)",
            "backends": rows,
            "int8_checks": checks,
        }
        print(
            f"\n{role} @ {input_hw[0]}x{input_hw[1]}, {args.threads} thread(s), {args.iters} steps, "
            f"weights: {ckpt or 'random'}, load average {os.getloadavg()[0]:.1f}"
        )
        print(
            f"  {'backend':<18}{'step p50':>10}{'step p99':>10}{'infer p50':>11}{'infer p99':>11}"
            f"{'x p50':>8}{'x p99':>8}"
        )
        for name, r in rows.items():
            print(
                f"  {name:<18}{r['step_p50_ms']:>8.2f}ms{r['step_p99_ms']:>8.2f}ms{r['inference_p50_ms']:>9.2f}ms"
                f"{r['inference_p99_ms']:>9.2f}ms{r['speedup_p50_vs_torch']:>8.2f}{r['speedup_p99_vs_torch']:>8.2f}"
            )
        for kind, c in checks.items():
            print(
                f"  {kind}: "
                + (
                    f"error {c['error']}"
                    if "error" in c
                    else f"max |diff| {c['max_abs']:.4f}, max linear-direction angle {c['max_angle_deg']:.2f} deg -> "
                    f"{'ACCEPTED' if c['accepted'] else 'REJECTED'} "
                    f"(tolerance {args.tol_angle_deg} deg, {args.tol_abs})"
                )
            )
    if "refine" in results["roles"]:
        rows = results["roles"]["refine"]["backends"]
        usable = ["torch", "onnxruntime"] + [
            f"ort-{k}" for k, c in results["roles"]["refine"]["int8_checks"].items() if c.get("accepted")
        ]
        best = min(usable, key=lambda n: rows[n]["step_p99_ms"])
        results["load_avg_end"] = list(os.getloadavg())
        results["refine_goal_10ms_p99"] = {
            "best_backend": best,
            "step_p99_ms": rows[best]["step_p99_ms"],
            "met": rows[best]["step_p99_ms"] <= 10.0,
        }
        print(
            f"\nrefine goal p99 <= 10 ms: best accepted backend {best} at {rows[best]['step_p99_ms']:.2f} ms -> "
            f"{'met' if rows[best]['step_p99_ms'] <= 10.0 else 'NOT met'}"
        )
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
