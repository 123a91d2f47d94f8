"""Reading a checkpoint file safely: ``torch.load(weights_only=True)`` with errors that name the file.

A checkpoint is only ever unpickled weights-only: tensors and plain containers.
A file holding other objects (a pickle payload) is refused before any of it
runs, and a truncated or garbage file is refused with the file's name and the
reason in one sentence, never torch's advice to retry with ``weights_only=False``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from servonet.errors import ServonetError

__all__ = ["load_checkpoint"]

_TORCH_BOILERPLATE = ("Weights only load failed", "Please file an issue", "Check the documentation", "In PyTorch 2.6")


def _reason(exc: BaseException) -> str:
    """The informative sentence of a torch.load failure."""
    paragraphs = [p.strip() for p in str(exc).split("\n\n") if p.strip()]
    kept = [p for p in paragraphs if not p.startswith(_TORCH_BOILERPLATE)]
    text = (kept[-1] if kept else paragraphs[0] if paragraphs else "").replace("WeightsUnpickler error:", "").strip()
    if not text:
        return f"{type(exc).__name__}: the file is empty or truncated"
    return f"{type(exc).__name__}: {text.splitlines()[0].split('. ')[0].rstrip('.')}"


def load_checkpoint(path: str | Path, error: type[ServonetError] = ServonetError, what: str = "checkpoint") -> dict:
    """The checkpoint dict at ``path``, loaded weights-only on the CPU.

    Args:
        path: the ``.ckpt`` file.
        error: the error class to raise (the calling stage's).
        what: the config key the path came from, for the message.

    Raises:
        error: the file is missing, not a torch checkpoint (truncated, garbage), holds
            objects other than tensors and containers, or is not a dict.
    """
    import torch

    path = Path(path)
    if not path.is_file():
        raise error(f"{what}={path}: no such file")
    try:
        ckpt: Any = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - torch raises UnpicklingError, RuntimeError, EOFError, ...
        raise error(
            f"{what}={path}: not a loadable weights-only checkpoint ({_reason(exc)}); "
            "give a .ckpt written by servonet-train"
        ) from None
    if not isinstance(ckpt, dict):
        raise error(f"{what}={path}: holds a {type(ckpt).__name__}, not a checkpoint dict")
    return ckpt
