"""The policy runtime: an exported folder run by onnxruntime.

Preprocessing contract (fixed by ``policy.json`` and the graph together): the
camera's uint8 RGB frame is resized to ``input_hw`` by
:func:`servonet.data.preprocess_image` (the DataModule's own resize), scaled
by ``scale`` (1/255) to float32, laid out NCHW; the graph's output is the raw
(6,) output of the policy's head (policy.json ``head``, :mod:`servonet.heads`):
the twist direction, or the offset to the arrival pose over the head's scales.
:meth:`Policy.preprocess` is the one implementation; :meth:`Policy.predict`
returns the head's quantity (direction, or offset in mm and deg).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from servonet.data import preprocess_image
from servonet.deploy.files import ONNX_FILE, POLICY_FORMAT, policy_files
from servonet.errors import ConfigError, PolicyError
from servonet.heads import HeadSpec

__all__ = ["ROLES", "Policy"]

_REQUIRED = ("format", "input_hw", "channel_order", "scale", "layout", "role", "input_name", "output_name")
ROLES = ("coarse", "refine")


def _resolve(
    path_or_uri: str | Path, cache_dir: str | Path | None, tracking_uri: str | None
) -> tuple[Path, Path, Path, Any]:
    """(folder, model.onnx, policy.json, RegisteredPolicy or None) of a folder or a ``models:/`` URI."""
    from servonet.deploy.fetch import fetch_policy

    text = str(path_or_uri)
    registered = None
    if text.startswith("models:/"):
        key = "tracking_uri"
        if tracking_uri is None:
            import os

            from servonet.paths import default_paths

            env = os.environ.get("MLFLOW_TRACKING_URI")
            tracking_uri, key = (
                (env, "$MLFLOW_TRACKING_URI") if env else (default_paths().mlflow_uri, "paths.mlflow_uri")
            )
        folder, registered = fetch_policy(text, tracking_uri, cache_dir, key)
    else:
        folder = Path(text)
        if not folder.is_dir():
            raise PolicyError(f"policy {text}: no such folder (give an exported folder or models:/name@alias)")
    return (folder, *policy_files(folder), registered)


class Policy:
    """An exported network ready to predict from camera frames.

    Use :meth:`load`. Attributes: ``folder``, ``meta`` (policy.json), ``role``,
    ``input_hw``, ``head`` (:class:`~servonet.heads.HeadSpec`), ``presence_threshold`` (the gate
    measured at export, :mod:`servonet.deploy.presence`; None when not measured), ``presence_blank_max``
    (its largest norm on a blank training frame, or None), ``registered`` (the resolved
    :class:`~servonet.deploy.fetch.RegisteredPolicy` of a ``models:/`` URI, else None).
    """

    def __init__(self, folder: Path, meta: dict, session: Any, registered: Any = None):
        self.folder = folder
        self.registered = registered
        self.meta = meta
        self.role: str = meta["role"]
        self.input_hw: tuple[int, int] = (int(meta["input_hw"][0]), int(meta["input_hw"][1]))
        self.head = HeadSpec.from_policy_meta(meta, str(folder))
        self._session = session
        self._input = meta["input_name"]
        self._scale = np.float32(meta["scale"])
        gate = meta.get("presence") or {}
        self.presence_threshold: float | None = gate.get("threshold")
        self.presence_blank_max: float | None = gate.get("blank_max")

    @classmethod
    def load(
        cls,
        path_or_uri: str | Path,
        threads: int = 1,
        cache_dir: str | Path | None = None,
        tracking_uri: str | None = None,
    ) -> Policy:
        """Opens an exported folder or ``models:/servonet-<role>@<alias>``.

        Args:
            path_or_uri: folder with ``model.onnx`` + ``policy.json``, or a
                ``models:/`` URI of the MLflow registry.
            threads: onnxruntime intra-op threads.
            cache_dir: where registry downloads go (default: a temp folder).
            tracking_uri: the MLflow store of a ``models:/`` URI (the app's
                ``paths.mlflow_uri``); None = ``$MLFLOW_TRACKING_URI``, else ``conf/paths``'s.

        Raises:
            PolicyError: missing files, malformed metadata, a model.onnx that does not
                load (truncated, garbage), or a graph whose input/output shapes disagree
                with policy.json.
        """
        import onnxruntime as ort

        folder, onnx_path, meta_path, registered = _resolve(path_or_uri, cache_dir, tracking_uri)
        for p in (meta_path, onnx_path):
            if not p.is_file():
                raise PolicyError(f"{p}: missing; export the checkpoint with servonet-export first")
        try:
            meta = json.loads(meta_path.read_text())
        except json.JSONDecodeError as exc:
            raise PolicyError(f"{meta_path}: not valid JSON ({exc}); re-export") from None
        if not isinstance(meta, dict):
            raise PolicyError(f"{meta_path}: a JSON {type(meta).__name__}, not an object; re-export")
        missing = [k for k in _REQUIRED if k not in meta]
        if missing:
            raise PolicyError(f"{meta_path}: missing keys {missing}; re-export with this servonet version")
        if meta["format"] != POLICY_FORMAT:
            raise PolicyError(f"{meta_path}: format {meta['format']}, this runtime reads {POLICY_FORMAT}; re-export")
        if meta["channel_order"] != "RGB" or meta["layout"] != "NCHW" or meta["role"] not in ROLES:
            raise PolicyError(
                f"{meta_path}: channel_order={meta['channel_order']!r}, layout={meta['layout']!r}, "
                f"role={meta['role']!r}; this runtime needs RGB, NCHW and a role in {ROLES}"
            )
        HeadSpec.from_policy_meta(meta, str(meta_path))  # a malformed head is refused naming the file
        if int(threads) < 1:
            raise ConfigError(f"threads must be >= 1, got {threads}")
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = int(threads)
        opts.inter_op_num_threads = 1
        try:
            session = ort.InferenceSession(str(onnx_path), opts, providers=["CPUExecutionProvider"])
        except Exception as exc:  # noqa: BLE001 - onnxruntime raises its own types (InvalidProtobuf, Fail, ...)
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else "empty file"
            raise PolicyError(
                f"{onnx_path}: not a loadable ONNX graph ({type(exc).__name__}: {first[:200]}); "
                "the file is truncated or damaged: re-export the checkpoint with servonet-export"
            ) from None
        policy = cls(folder, meta, session, registered)
        policy._check_graph()
        return policy

    def _check_graph(self) -> None:
        inputs, outputs = self._session.get_inputs(), self._session.get_outputs()
        if len(inputs) != 1 or inputs[0].name != self._input:
            raise PolicyError(
                f"{self.folder / ONNX_FILE}: graph inputs {[i.name for i in inputs]}, policy.json says "
                f"{self._input!r}; re-export"
            )
        shape = inputs[0].shape
        if len(shape) != 4 or shape[1] != 3 or list(shape[2:]) != list(self.input_hw):
            raise PolicyError(
                f"{self.folder / ONNX_FILE}: input shape {shape}, policy.json input_hw {list(self.input_hw)} "
                "(expected [batch, 3, H, W]); re-export"
            )
        out_shape = outputs[0].shape
        if len(outputs) != 1 or len(out_shape) != 2 or out_shape[1] != 6:
            raise PolicyError(f"{self.folder / ONNX_FILE}: output shape {out_shape}, expected [batch, 6]")

    def check_camera(self, size_hw: tuple[int, int]) -> None:
        """Raises PolicyError unless frames of ``size_hw`` fit this policy.

        The frame size must be the one the network was trained on (policy.json
        ``frame_hw``, when recorded): a different size means a different
        field of view or scale after the resize. Without ``frame_hw`` the
        aspect ratio must match ``input_hw``.
        """
        size = (int(size_hw[0]), int(size_hw[1]))
        frame_hw = self.meta.get("frame_hw")
        if frame_hw is not None and tuple(int(v) for v in frame_hw) != size:
            raise PolicyError(
                f"camera frames are {size[1]}x{size[0]} but the {self.role} policy in {self.folder} was trained on "
                f"{frame_hw[1]}x{frame_hw[0]} frames; use a matching camera setting or retrain"
            )
        try:
            preprocess_image(np.zeros((*size, 3), np.uint8), self.input_hw)
        except ConfigError as exc:
            raise PolicyError(f"camera frames {size[1]}x{size[0]} do not fit the {self.role} policy: {exc}") from None

    def reference_view(self) -> Any:
        """The die's goal view measured on the training data (:class:`servonet.vision.ReferenceView`).

        Raises:
            PolicyError: policy.json has none (exported before it existed, or with
                ``reference_view.enabled=false``): the mount calibration cannot run with this policy.
        """
        from servonet.vision.reference import ReferenceView

        data = self.meta.get("reference_view")
        if data is None:
            raise PolicyError(
                f"the {self.role} policy in {self.folder} has no reference_view in policy.json (exported without it), "
                "so the mount calibration has nothing to match; re-export it with servonet-export "
                "(reference_view.enabled=true) or run without the mount calibration"
            )
        return ReferenceView.from_dict(data, str(self.folder / "policy.json"))

    def preprocess(self, image: np.ndarray) -> np.ndarray:
        """(H, W, 3) uint8 RGB -> (1, 3, h, w) float32 in [0, 1] (the training pipeline's pixels)."""
        img = np.asarray(image)
        if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
            raise PolicyError(f"the {self.role} policy needs an (H, W, 3) uint8 RGB frame, got {img.shape} {img.dtype}")
        small = preprocess_image(img, self.input_hw)
        return (small.astype(np.float32) * self._scale).transpose(2, 0, 1)[None]

    def run(self, batch: np.ndarray) -> np.ndarray:
        """Raw graph call: (B, 3, h, w) float32 -> (B, 6) float32."""
        return self._session.run(None, {self._input: np.ascontiguousarray(batch, dtype=np.float32)})[0]

    def predict(self, image: np.ndarray) -> np.ndarray:
        """One camera frame -> (6,) float64: the raw twist direction, or the offset ``[mm, deg]`` (offset head)."""
        return self.head.to_physical(self.run(self.preprocess(image))[0])

    def __repr__(self) -> str:
        return (
            f"Policy(role={self.role!r}, head={self.head.kind!r}, input_hw={list(self.input_hw)}, "
            f"folder={str(self.folder)!r})"
        )
