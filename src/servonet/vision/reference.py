"""The policies' reference goal view: where the die's image sits when the TCP is over it.

A network trained on a dataset has learnt to stop when the die's image looks as it
did at the end of the dataset's approaches; with the camera off its nominal mount
the die's image is elsewhere when the TCP is over the die, so the network stops off
the die (:mod:`servonet.vision.mount` corrects this). This module measures that
goal view from the training data itself, camera-model-free:

for each reference height (TCP z, base frame), the frames whose TCP z lies within
``band_mm`` of it and whose TCP is within ``radius_mm`` (xy) of the trajectory's die
(meta.json ``trajectories``) are searched for the die (:func:`~servonet.vision.die.detect_die`);
the die's image position is fit as ``p = p0 + J (die - tcp)_xy`` (least squares, once
more without the points beyond ``trim_mads`` robust deviations) and ``p0``, the image
position with the TCP exactly over the die, is the median of ``p - J (die - tcp)_xy``.
``J`` (px/mm) is kept too: with it a die seen in a frame says how far it lies from under
the TCP (:mod:`servonet.control.image_xy`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from servonet.errors import ExportError, PolicyError, ServonetError
from servonet.validation import check_each_in_range, check_range
from servonet.vision.config import DieDetectConfig

__all__ = ["ReferenceView", "ReferenceViewConfig", "reference_view"]

_MAD_TO_STD = 1.4826


@dataclass
class ReferenceViewConfig:
    """How ``servonet-export`` measures the reference view (stored in policy.json).

    Attributes:
        enabled: measure it (false: policy.json without ``reference_view``; no mount calibration).
        required: a dataset that cannot give it (too few frames showing the die at a height) fails
            the export; false: the policy is exported without it, saying so (the mount
            calibration then refuses it).
        heights_above_arrival_mm: reference heights above the dataset's z_a (``grid.z_arrival_mm``), mm;
            the mount calibration views the die at the same TCP heights.
        band_mm: frames within this TCP height of a reference height are used, mm.
        radius_mm: frames whose TCP is farther than this (xy) from the die are not used, mm.
        min_frames: fewest frames with the die found for a height to count.
        trim_mads: residual beyond this many robust deviations drops a frame from the fit.
        detect: the die detector's thresholds.
    """

    enabled: bool = True
    required: bool = False
    heights_above_arrival_mm: list[float] = field(default_factory=lambda: [0.0, 8.0, 16.0])
    band_mm: float = 1.0
    radius_mm: float = 3.0
    min_frames: int = 10
    trim_mads: float = 3.0
    detect: DieDetectConfig = field(default_factory=DieDetectConfig)

    def __post_init__(self) -> None:
        check_each_in_range(self, "heights_above_arrival_mm", 0.0, 200.0)
        check_range(self, "band_mm", 0.0, 20.0, lo_open=True)
        check_range(self, "radius_mm", 0.0, 50.0, lo_open=True)
        check_range(self, "min_frames", 3, None)
        check_range(self, "trim_mads", 1.0, 100.0)


@dataclass(frozen=True)
class ReferenceView:
    """The die's image with the TCP over it, per reference height (the policy's goal view).

    Attributes:
        heights_mm: (K,) TCP heights z (base frame), ascending, mm.
        u_px: (K,) die centroid column, px.
        v_px: (K,) die centroid row, px.
        area_px: (K,) median die blob area, px².
        count: (K,) frames used per height.
        spread_px: (K,) robust deviation of the frames' centroids around the fit, px.
        image_hw: frame size ``(H, W)``, px.
        detect: the detector's thresholds it was measured with (the calibration uses the same).
        jacobian_px_mm: (K, 2, 2) ``J`` per height: ``(u, v) - (u0, v0) = J (die - tcp)_xy``,
            px/mm (base-frame xy at the working orientation). None: exported before it was kept.
    """

    heights_mm: tuple[float, ...]
    u_px: tuple[float, ...]
    v_px: tuple[float, ...]
    area_px: tuple[float, ...]
    count: tuple[int, ...]
    spread_px: tuple[float, ...]
    image_hw: tuple[int, int]
    detect: DieDetectConfig
    jacobian_px_mm: tuple[tuple[tuple[float, float], tuple[float, float]], ...] | None = None

    def uv_px(self) -> np.ndarray:
        """(K, 2) die centroids ``(u, v)``, px."""
        return np.column_stack([self.u_px, self.v_px])

    def describe(self) -> str:
        """One line: the die's image per height and the frames it comes from."""
        views = zip(self.heights_mm, self.u_px, self.v_px, self.count, strict=True)
        return "reference view (die under the TCP) at z = " + ", ".join(
            f"{z:.1f} mm: ({u:.1f}, {v:.1f}) px over {n} frames" for z, u, v, n in views
        )

    def as_dict(self) -> dict:
        """Plain JSON-ready dict (policy.json ``reference_view``), units in the keys."""
        return {k: (v if isinstance(v, dict) or v is None else list(v)) for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, data: Any, where: str) -> ReferenceView:
        """Parses :meth:`as_dict`'s output.

        Raises:
            PolicyError: missing keys or lengths that disagree, naming ``where``.
        """
        try:
            view = cls(
                heights_mm=tuple(float(x) for x in data["heights_mm"]),
                u_px=tuple(float(x) for x in data["u_px"]),
                v_px=tuple(float(x) for x in data["v_px"]),
                area_px=tuple(float(x) for x in data["area_px"]),
                count=tuple(int(x) for x in data["count"]),
                spread_px=tuple(float(x) for x in data["spread_px"]),
                image_hw=(int(data["image_hw"][0]), int(data["image_hw"][1])),
                detect=DieDetectConfig(**data["detect"]),
                jacobian_px_mm=_jacobians(data.get("jacobian_px_mm")),
            )
        except (KeyError, TypeError, ValueError, IndexError, ServonetError) as exc:
            raise PolicyError(f"{where}: reference_view is malformed ({exc!r}); re-export the policy") from None
        k = len(view.heights_mm)
        lengths = [len(getattr(view, n)) for n in ("u_px", "v_px", "area_px", "count", "spread_px")]
        if view.jacobian_px_mm is not None:
            lengths.append(len(view.jacobian_px_mm))
        if k < 2 or any(n != k for n in lengths):
            raise PolicyError(f"{where}: reference_view needs >= 2 heights with one value each; re-export the policy")
        return view


def _jacobians(data: Any) -> tuple[tuple[tuple[float, float], tuple[float, float]], ...] | None:
    """policy.json's ``jacobian_px_mm`` ((K, 2, 2) nested lists) as tuples; None stays None."""
    if data is None:
        return None
    return tuple(((float(j[0][0]), float(j[0][1])), (float(j[1][0]), float(j[1][1]))) for j in data)


def _height_stats(
    uv: np.ndarray, offsets_mm: np.ndarray, areas: np.ndarray, trim_mads: float
) -> tuple[float, float, float, float, int]:
    """``(u0, v0, area, spread_px, count)`` of the robust fit ``uv = p0 + offsets J^T``."""
    design = np.column_stack([np.ones(len(uv)), offsets_mm])
    keep = np.ones(len(uv), bool)
    for _ in range(2):
        coef, *_ = np.linalg.lstsq(design[keep], uv[keep], rcond=None)
        resid = np.linalg.norm(uv - design @ coef, axis=1)
        scale = max(_MAD_TO_STD * float(np.median(resid[keep])), 0.5)
        keep = resid <= trim_mads * scale
    p0 = np.median(uv[keep] - offsets_mm[keep] @ coef[1:], axis=0)
    spread = _MAD_TO_STD * float(np.median(np.linalg.norm(uv[keep] - design[keep] @ coef, axis=1)))
    return float(p0[0]), float(p0[1]), float(np.median(areas[keep])), spread, int(keep.sum())


def _scaled_jacobians(
    found: list[np.ndarray], stats: list[tuple], trim_mads: float, above_mm: float
) -> list[np.ndarray]:
    """(2, 2) ``J`` per height from one fit: ``J_k = sqrt(area_k) M``.

    The image's px per mm goes as 1/depth, as the die's linear size does, so one matrix ``M``
    scaled by ``sqrt(area)`` serves every height; fit by least squares on ``uv - p0_k =
    sqrt(area_k) M (die - tcp)``, once more without the residuals beyond ``trim_mads`` robust
    deviations, over the frames whose blob is not cut by the border, at the heights above
    ``above_mm`` (the arrival's band holds the lines' ends: offsets too small to fit, and a die
    ~340 px across whose image no longer moves linearly). Measured on the demo's refine data against
    sim renders (the die placed off the TCP by 1-2.8 mm, z_a to 16 mm above): this fit reads the
    offsets 3-11 % short; J fit per height, up to 36 % at z_a (4-8 % above); one fit over all
    three heights, z_a's included, 10-28 % short at every height.

    Args:
        found: per height, (N, 6) ``u, v, area, dx, dy, on_border`` rows.
        stats: per height, ``(z, u0, v0, area, ...)`` (:func:`_height_stats`).
        trim_mads: see :class:`ReferenceViewConfig`.
        above_mm: the fit uses the heights above this TCP z (all where none is), mm.
    """
    fit = [k for k, st in enumerate(stats) if st[0] > above_mm] or list(range(len(stats)))
    x_rows, r_rows = [], []
    for a, (_, u0, v0, area, *_) in ((found[k], stats[k]) for k in fit):
        inside = a[a[:, 5] == 0]
        x_rows.append(np.sqrt(area) * inside[:, 3:5])
        r_rows.append(inside[:, :2] - np.array([u0, v0]))
    x, r = np.concatenate(x_rows), np.concatenate(r_rows)
    keep = np.ones(len(x), bool)
    for _ in range(2):
        coef, *_ = np.linalg.lstsq(x[keep], r[keep], rcond=None)
        resid = np.linalg.norm(r - x @ coef, axis=1)
        keep = resid <= trim_mads * max(_MAD_TO_STD * float(np.median(resid[keep])), 0.5)
    return [np.sqrt(st[3]) * coef.T for st in stats]


def reference_view(datasets: list[str | Path], cfg: ReferenceViewConfig) -> ReferenceView:
    """Measures the reference view on the frames of ``datasets`` (one kind, one frame size).

    Args:
        datasets: dataset folders (the policy's training data).
        cfg: heights, frame selection and detector.

    Returns:
        The reference view.

    Raises:
        ExportError: no dataset, datasets of other frame sizes or arrival heights, or a
            height with fewer than ``min_frames`` frames showing the die.
    """
    from servonet.data import decode_png, load_dataset
    from servonet.vision.die import detect_die

    if not datasets:
        raise ExportError("reference view: no training dataset recorded; give reference_view.enabled=false")
    rows: list[tuple[float, np.ndarray, Path]] = []  # (tcp z, die - tcp xy, png)
    sizes, arrivals = set(), set()
    for folder in map(Path, datasets):
        meta, table = load_dataset(folder)
        sizes.add(tuple(int(v) for v in meta["image_hw"]))
        arrivals.add(float(meta["grid"]["z_arrival_mm"]))
        dies = {int(t["trajectory"]): (t["die_x_mm"], t["die_y_mm"], t["blank"]) for t in meta["trajectories"]}
        xs, ys, zs = table.floats["tcp_x"], table.floats["tcp_y"], table.floats["tcp_z"]
        for i, (name, traj) in enumerate(zip(table.names, table.ints["trajectory"], strict=True)):
            die_x, die_y, blank = dies[int(traj)]
            offset = np.array([die_x - xs[i], die_y - ys[i]])
            if not blank and np.linalg.norm(offset) <= cfg.radius_mm:
                rows.append((float(zs[i]), offset, folder / "frames" / name))
    if len(sizes) != 1 or len(arrivals) != 1:
        raise ExportError(f"reference view: datasets {datasets} differ in frame size {sizes} or z_a {arrivals}")
    z_a = arrivals.pop()
    stats, per_height = [], []
    for h in sorted(z_a + d for d in cfg.heights_above_arrival_mm):
        found = []
        for z, offset, png in rows:
            if abs(z - h) <= cfg.band_mm:
                f = detect_die(decode_png(png.read_bytes(), str(png)), cfg.detect)
                if f is not None:
                    found.append((f.u_px, f.v_px, f.area_px, *offset, float(f.on_border)))
        if len(found) < cfg.min_frames:
            raise ExportError(
                f"reference view: {len(found)} frames of {datasets} show the die at TCP z = {h:.1f} +- "
                f"{cfg.band_mm} mm within {cfg.radius_mm} mm of it (need {cfg.min_frames}); change "
                "reference_view.heights_above_arrival_mm / band_mm / radius_mm or the detector thresholds"
            )
        a = np.asarray(found)
        per_height.append(a)
        stats.append((h, *_height_stats(a[:, :2], a[:, 3:5], a[:, 2], cfg.trim_mads)))
    jacobians = _scaled_jacobians(per_height, stats, cfg.trim_mads, above_mm=z_a + cfg.band_mm)
    cols = list(zip(*stats, strict=True))
    return ReferenceView(
        heights_mm=tuple(cols[0]),
        u_px=tuple(cols[1]),
        v_px=tuple(cols[2]),
        area_px=tuple(cols[3]),
        spread_px=tuple(cols[4]),
        count=tuple(int(c) for c in cols[5]),
        image_hw=sizes.pop(),  # type: ignore[arg-type]
        detect=cfg.detect,
        jacobian_px_mm=_jacobians([j.tolist() for j in jacobians]),
    )
