"""The "no target, no motion" gate of one policy, measured on its own data at export.

The controller zeroes the twist when the norm of a network's raw linear output
is below a threshold (thesis ch. 7: blank frames are labelled 0). Where that
threshold belongs depends on the network: the demo's first coarse net gave at
most 0.13 on blank tables, the varied-world one up to 0.40 on the nominal
table, above the fixed 0.25, so it wandered on a blank table. The export
measures the norm on the dataset's blank frames (label 0) and on its die frames
above ``die_above_z_mm`` (the coarse net's working range: its output below the
refine hand-over height is never used) and stores the gate in policy.json:

    threshold = (blank_max + die_q) / 2,   die_q = quantile(die norms, die_quantile)

None when the data has no blank frames (nothing is measured then) or the two
overlap (``blank_max >= die_q``): the controller then keeps its configured
``control.presence_threshold``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from servonet.data import decode_png, load_dataset
from servonet.errors import ExportError

__all__ = ["PresenceGate", "measure_presence"]


@dataclass(frozen=True)
class PresenceGate:
    """The measured gate (norms are unitless: labels are unit vectors, blanks 0).

    Attributes:
        threshold: the gate, or None when the data cannot place one.
        blank_max: largest norm on a blank frame (None without blanks).
        die_quantile: the quantile of the die-frame norms used.
        die_q: that quantile of the die-frame norms (None: not measured).
        n_blank: blank frames measured.
        n_die: die frames measured.
        die_above_z_mm: die frames were those with the TCP above this, mm.
        datasets: the dataset folders.
    """

    threshold: float | None
    blank_max: float | None
    die_quantile: float
    die_q: float | None
    n_blank: int
    n_die: int
    die_above_z_mm: float
    datasets: list[str]

    def as_dict(self) -> dict:
        """JSON-ready (policy.json ``presence``)."""
        return asdict(self)


def _pick(rng: np.random.Generator, rows: list[tuple[Path, str]], n: int) -> list[tuple[Path, str]]:
    if len(rows) <= n:
        return rows
    return [rows[i] for i in np.sort(rng.choice(len(rows), size=n, replace=False))]


def measure_presence(
    predict_norm: Callable[[np.ndarray], float],
    datasets: Sequence[str | Path],
    frames: int,
    die_above_z_mm: float,
    die_quantile: float,
    seed: int = 0,
) -> PresenceGate:
    """Measures the gate of one network on its datasets.

    Args:
        predict_norm: ``image (H, W, 3) uint8 RGB -> ||raw linear output||`` of the exported policy.
        datasets: dataset folders (the training run's ``data.paths``).
        frames: at most this many blank and this many die frames (random, ``seed``).
        die_above_z_mm: only die frames with ``tcp_z`` above this count, mm (a
            refine export passes -inf: its whole range is below the hand-over).
        die_quantile: quantile of the die norms the gate keeps clear of, in (0, 0.5].
        seed: frame sampling seed.

    Raises:
        ExportError: no dataset, bad settings, or no die frame above ``die_above_z_mm``.
    """
    if not datasets:
        raise ExportError("presence: no dataset to measure the gate on; give parity.dataset or train on a dataset")
    if frames < 1 or not 0.0 < die_quantile <= 0.5:
        raise ExportError(f"presence: frames={frames} must be >= 1 and die_quantile={die_quantile} in (0, 0.5]")
    blank_rows: list[tuple[Path, str]] = []
    die_rows: list[tuple[Path, str]] = []
    for ds in datasets:
        folder = Path(ds)
        _, table = load_dataset(folder)
        blank, z = table.ints["blank"], table.floats["tcp_z"]
        for name, b, zi in zip(table.names, blank, z, strict=True):
            if b:
                blank_rows.append((folder, name))
            elif zi > die_above_z_mm:
                die_rows.append((folder, name))
    if not blank_rows:
        return PresenceGate(None, None, die_quantile, None, 0, 0, die_above_z_mm, [str(d) for d in datasets])
    if not die_rows:
        raise ExportError(f"presence: no die frame above z = {die_above_z_mm} mm in {[str(d) for d in datasets]}")
    rng = np.random.default_rng(seed)

    def norms(rows: list[tuple[Path, str]]) -> np.ndarray:
        out = []
        for folder, name in _pick(rng, rows, frames):
            path = folder / "frames" / name
            out.append(float(predict_norm(decode_png(path.read_bytes(), str(path)))))
        return np.asarray(out)

    die = norms(die_rows)
    die_q = float(np.quantile(die, die_quantile))
    blank = norms(blank_rows)
    blank_max = float(blank.max())
    threshold = None if blank_max >= die_q else (blank_max + die_q) / 2.0
    return PresenceGate(
        threshold=threshold,
        blank_max=blank_max,
        die_quantile=die_quantile,
        die_q=die_q,
        n_blank=len(blank),
        n_die=len(die),
        die_above_z_mm=die_above_z_mm,
        datasets=[str(Path(d).resolve()) for d in datasets],
    )
