"""The layout of an exported policy folder: its file names and policy.json's format version.

A folder written by :func:`servonet.deploy.export.export_policy` holds
``model.onnx``, ``model.ts`` and ``policy.json``; the same folder logged as an
MLflow ``onnx`` model keeps ``policy.json`` among the flavor's extra files.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["EXTRA_DIR", "ONNX_FILE", "POLICY_FILE", "POLICY_FORMAT", "TORCHSCRIPT_FILE", "policy_files"]

POLICY_FILE = "policy.json"
ONNX_FILE = "model.onnx"
TORCHSCRIPT_FILE = "model.ts"
POLICY_FORMAT = 1
"""Version of the policy.json layout."""
EXTRA_DIR = "extra_files"
"""Where MLflow's onnx flavor keeps extra files inside a model folder."""


def policy_files(folder: Path) -> tuple[Path, Path]:
    """``(model.onnx, policy.json)`` of an exported folder or of a downloaded MLflow model folder."""
    if (folder / "MLmodel").is_file():  # the onnx flavor's data file is model.onnx too
        return folder / ONNX_FILE, folder / EXTRA_DIR / POLICY_FILE
    return folder / ONNX_FILE, folder / POLICY_FILE
