"""The evaluation's outputs: ``report.json``, ``report.md``, ``episodes.csv``, plots.

``report.json`` holds, at top level, the aggregate of the primary baseline
(the first listed: ``episodes``, ``success_rate``, ``final_error_mm:
{median, p95, max}``, ...), then ``by_baseline`` and ``groups`` (one entry per
baseline × scenario). Plots: final-error histogram per baseline, final TCP
positions over the workspace (die positions coloured by error), and
per-scenario bars of success rate and p95 error.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from servonet.evaluation.metrics import aggregate

__all__ = ["build_report", "write_report", "report_markdown", "plot_report", "scenario_table", "failure_counts"]


def _clean(obj: object) -> object:
    """JSON-safe copy: NaN/inf -> None, numpy scalars -> Python."""
    if isinstance(obj, Mapping):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def build_report(rows: pd.DataFrame, extra: Mapping[str, object] | None = None) -> dict[str, object]:
    """The report dict from per-episode rows (columns ``baseline``, ``scenario`` + metrics).

    Args:
        rows: one row per episode, in baseline order (the first baseline is primary).
        extra: added at top level (config, policies, command, ...).
    """
    baselines = list(dict.fromkeys(rows["baseline"]))
    primary = baselines[0]
    report: dict[str, object] = {"baseline": primary, **aggregate(rows[rows["baseline"] == primary])}
    report["by_baseline"] = {b: aggregate(rows[rows["baseline"] == b]) for b in baselines}
    report["groups"] = [
        {"baseline": b, "scenario": s, **aggregate(g), "failures": failure_counts(g)}
        for (b, s), g in rows.groupby(["baseline", "scenario"], sort=False)
    ]
    if extra:
        report.update(extra)
    return _clean(report)  # type: ignore[return-value]


def failure_counts(rows: pd.DataFrame) -> dict[str, int]:
    """How the failed episodes ended: ``missed`` (reached z_a off target) or the stop reason."""
    failed = rows[~rows["success"].astype(bool)]
    kinds = np.where(failed["reached"].astype(bool), "missed", failed["stop_reason"].astype(str))
    return {str(k): int(n) for k, n in zip(*np.unique(kinds, return_counts=True), strict=True)}


def _fmt(v: object, digits: int = 3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def report_markdown(report: Mapping[str, Any]) -> str:
    """A markdown table: one line per baseline × scenario, then per baseline."""
    head = (
        "| baseline | scenario | episodes | success | final error median / p95 / max (mm) "
        "| final yaw error median / p95 (deg) "
        "| error at h median / p95 (mm) | time to target (s) | path (mm) | max q̇/limit | min manip. | safety events |\n"
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n"
    )

    def line(b: str, s: str, g: Mapping[str, Any]) -> str:
        e, h = g["final_error_mm"], g["handover_error_mm"]
        y = g.get("final_yaw_error_deg") or {}
        return (
            f"| {b} | {s} | {g['episodes']} | {100 * g['success_rate']:.1f} % "
            f"| {_fmt(e['median'])} / {_fmt(e['p95'])} / {_fmt(e['max'])} "
            f"| {_fmt(y.get('median'))} / {_fmt(y.get('p95'))} | {_fmt(h['median'])} / {_fmt(h['p95'])} "
            f"| {_fmt(g['time_to_target_s']['median'])} | {_fmt(g['path_length_mm_median'], 4)} "
            f"| {_fmt(g['max_joint_speed_ratio'])} | {_fmt(g['min_manipulability'])} | {g['safety_events']} |\n"
        )

    body = "".join(line(g["baseline"], g["scenario"], g) for g in report["groups"])
    body += "".join(line(f"**{b}**", "all", g) for b, g in report["by_baseline"].items())
    return "# Evaluation\n\n" + head + body + "\n" + scenario_table(report)


def scenario_table(report: Mapping[str, Any]) -> str:
    """One row per scenario, the baselines side by side: success, p95 final error, how failures ended."""
    baselines = list(report["by_baseline"])
    cells: dict[str, dict[str, str]] = {}
    for g in report["groups"]:
        e = g["final_error_mm"]
        fails = ", ".join(f"{k} {n}" for k, n in g.get("failures", {}).items()) or "–"
        cells.setdefault(g["scenario"], {})[g["baseline"]] = (
            f"{100 * g['success_rate']:.1f} % of {g['episodes']} | {_fmt(e['p95'])} | {fails}"
        )
    head = "| scenario | " + " | ".join(f"{b}: success | p95 (mm) | failures" for b in baselines) + " |\n"
    head += "| --- |" + " ---: | ---: | --- |" * len(baselines) + "\n"
    body = "".join(
        f"| {s} | " + " | ".join(row.get(b, "– | – | –") for b in baselines) + " |\n" for s, row in cells.items()
    )
    return "## By scenario\n\n" + head + body


def plot_report(rows: pd.DataFrame, out_dir: str | Path, threshold_mm: float) -> list[Path]:
    """Writes ``error_hist.png``, ``final_positions.png``, ``scenario_bars.png``; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    baselines = list(dict.fromkeys(rows["baseline"]))
    with_die = rows[np.isfinite(rows["final_error_mm"].to_numpy(dtype=float))]
    paths = []

    fig, ax = plt.subplots(figsize=(6, 4))
    if len(with_die):
        hi = max(float(with_die["final_error_mm"].max()), threshold_mm) * 1.05
        bins = np.linspace(0.0, hi, 30)
        for b in baselines:
            ax.hist(with_die.loc[with_die["baseline"] == b, "final_error_mm"], bins=list(bins), alpha=0.55, label=b)
    ax.axvline(threshold_mm, color="k", ls="--", lw=1, label=f"success ≤ {threshold_mm:g} mm")
    ax.set_xlabel("final TCP–die xy error (mm)")
    ax.set_ylabel("episodes")
    ax.legend()
    fig.tight_layout()
    paths.append(out / "error_hist.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(
        len(baselines), 2, figsize=(10, 2.9 * len(baselines)), squeeze=False, gridspec_kw={"width_ratios": [2.4, 1]}
    )
    vmax = max(threshold_mm * 2, float(with_die["final_error_mm"].quantile(0.95)) if len(with_die) else 1.0)
    lim = max(
        threshold_mm * 1.5,
        float(np.nanmax(np.abs(with_die[["final_dx_mm", "final_dy_mm"]].to_numpy()))) * 1.1 if len(with_die) else 1.0,
    )
    circle = np.linspace(0, 2 * np.pi, 100)
    for (ax, ax2), b in zip(axes, baselines, strict=True):
        g = with_die[with_die["baseline"] == b]
        sc = ax.scatter(
            g["die_final_y_mm"], g["die_final_x_mm"], c=g["final_error_mm"], cmap="viridis", vmin=0, vmax=vmax, s=22
        )
        ax.set_title(f"{b}: die positions, colour = final error")
        ax.set_xlabel("y (mm)")
        ax.set_ylabel("x (mm)")
        ax.set_aspect("equal")
        ax.invert_xaxis()
        fig.colorbar(sc, ax=ax, shrink=0.9, label="final error (mm)")
        ax2.scatter(g["final_dy_mm"], g["final_dx_mm"], s=10, c=np.where(g["success"], "tab:green", "tab:red"))
        ax2.plot(threshold_mm * np.cos(circle), threshold_mm * np.sin(circle), "k--", lw=0.8)
        ax2.set_xlim(lim, -lim)
        ax2.set_ylim(-lim, lim)
        ax2.set_aspect("equal")
        ax2.set_title("final TCP − die")
        ax2.set_xlabel("dy (mm)")
        ax2.set_ylabel("dx (mm)")
    fig.tight_layout()
    paths.append(out / "final_positions.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

    scenarios = list(dict.fromkeys(rows["scenario"]))
    width = 0.8 / len(baselines)
    xs = np.arange(len(scenarios))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(max(8, 1.6 * len(scenarios) * 2), 4))
    for k, b in enumerate(baselines):
        sr, p95 = [], []
        for s in scenarios:
            g = rows[(rows["baseline"] == b) & (rows["scenario"] == s)]
            sr.append(100 * g["success"].astype(float).mean() if len(g) else np.nan)
            e = g["final_error_mm"].to_numpy(dtype=float)
            e = e[np.isfinite(e)]
            p95.append(np.percentile(e, 95) if e.size else np.nan)
        a1.bar(xs + k * width, sr, width, label=b)
        a2.bar(xs + k * width, p95, width, label=b)
    for ax, lab in ((a1, "success (%)"), (a2, "p95 final error (mm)")):
        ax.set_xticks(xs + width * (len(baselines) - 1) / 2, scenarios, rotation=30, ha="right")
        ax.set_ylabel(lab)
    a2.axhline(threshold_mm, color="k", ls="--", lw=1)
    a1.legend(fontsize=8)
    fig.tight_layout()
    paths.append(out / "scenario_bars.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths


def write_report(
    rows: pd.DataFrame, out_dir: str | Path, threshold_mm: float, extra: Mapping[str, object] | None = None
) -> dict[str, object]:
    """Writes ``episodes.csv``, ``report.json``, ``report.md`` and the plots into ``out_dir``.

    Returns:
        The report dict (as written to ``report.json``), with ``plots`` listing the PNGs.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows.to_csv(out / "episodes.csv", index=False)
    report = build_report(rows, extra)
    report["plots"] = [p.name for p in plot_report(rows, out, threshold_mm)]
    (out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    (out / "report.md").write_text(report_markdown(report))
    return report
