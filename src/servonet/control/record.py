"""Run record of an episode: per-step table, plots, summary and timing.

Files written into the output folder by :func:`write_record`::

    steps.csv, steps.parquet   one row per tick (see run_episode)
    summary.json               reached, final_error_mm, steps, ... (+ timing)
    timing.json                per-section p50/p99/max (ms), overruns, the measured loop period (rig clock)
    plots/tcp_path.png, plots/joint_speeds.png, plots/branch_timeline.png
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from servonet.control.episode import EpisodeResult
from servonet.control.safety import SafetyStatus
from servonet.kinematics import MECA500, ArmModel

__all__ = ["plot_episode", "write_record"]


def plot_episode(result: EpisodeResult, plots_dir: str | Path, arm: ArmModel = MECA500, dpi: int = 110) -> list[Path]:
    """TCP path, joint speeds against the limits, branch/network/safety timeline (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plots_dir = Path(plots_dir)
    plots_dir.mkdir(parents=True, exist_ok=True)
    df = result.steps
    t = df["t_s"].to_numpy() - df["t_s"].iloc[0]
    out = []

    fig, (ax_xy, ax_z) = plt.subplots(1, 2, figsize=(10, 4.2))
    ax_xy.plot(df["tcp_y_mm"], df["tcp_x_mm"], "-", lw=1.5, label="TCP")
    ax_xy.plot(df["tcp_y_mm"].iloc[0], df["tcp_x_mm"].iloc[0], "go", label="start")
    target = result.summary.get("target_xy_mm")
    if target:
        ax_xy.plot(target[1], target[0], "r*", ms=12, label="die (end)")
    ax_xy.set_xlabel("y [mm]")
    ax_xy.set_ylabel("x [mm]")
    ax_xy.set_title("TCP path (top view)")
    ax_xy.axis("equal")
    ax_xy.legend(fontsize=8)
    ax_z.plot(t, df["tcp_z_mm"], lw=1.5)
    ax_z.set_xlabel("t [s]")
    ax_z.set_ylabel("z [mm]")
    ax_z.set_title("TCP height")
    fig.tight_layout()
    out.append(plots_dir / "tcp_path.png")
    fig.savefig(out[-1], dpi=dpi)
    plt.close(fig)

    limits = arm.joint_speed_limits_deg_s
    fig, ax = plt.subplots(figsize=(10, 4.2))
    for j in range(6):
        line = ax.plot(t, np.abs(df[f"qdot_cmd{j + 1}"]) / limits[j], lw=1.2, label=f"J{j + 1} sent")[0]
        raw = np.abs(df[f"qdot_raw{j + 1}"].replace([np.inf, -np.inf], np.nan)) / limits[j]
        ax.plot(t, raw, "--", lw=0.8, color=line.get_color(), alpha=0.6)
    ax.axhline(1.0, color="k", lw=1, ls=":", label="Table 3.1 limit")
    ax.set_yscale("symlog", linthresh=0.01)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|qdot| / limit  (dashed: before safety)")
    ax.set_title("Joint speeds against the limits")
    ax.legend(fontsize=7, ncol=4)
    fig.tight_layout()
    out.append(plots_dir / "joint_speeds.png")
    fig.savefig(out[-1], dpi=dpi)
    plt.close(fig)

    fig, axes = plt.subplots(3, 1, figsize=(10, 4.8), sharex=True)
    for ax, col in zip(axes[:2], ("branch", "network"), strict=True):
        cats = sorted(df[col].unique())
        ax.step(t, [cats.index(v) for v in df[col]], where="post")
        ax.set_yticks(range(len(cats)), cats)
        ax.set_ylabel(col)
    flags = [f for f in SafetyStatus if f]
    status = df["safety_status"].to_numpy()
    for i, flag in enumerate(flags):
        on = (status & int(flag)) != 0
        axes[2].plot(t[on], np.full(on.sum(), i), "|", ms=8)
    axes[2].set_yticks(range(len(flags)), [f.name for f in flags], fontsize=6)
    axes[2].set_ylabel("safety")
    axes[2].set_xlabel("t [s]")
    fig.tight_layout()
    out.append(plots_dir / "branch_timeline.png")
    fig.savefig(out[-1], dpi=dpi)
    plt.close(fig)
    return out


def write_record(result: EpisodeResult, out_dir: str | Path, arm: ArmModel = MECA500, plots: bool = True) -> list[Path]:
    """Writes the table, summary, timing and plots of an episode into ``out_dir``.

    Returns:
        The files written.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = [out_dir / "steps.csv", out_dir / "steps.parquet", out_dir / "summary.json", out_dir / "timing.json"]
    result.steps.to_csv(files[0], index=False)
    result.steps.to_parquet(files[1], index=False)
    files[2].write_text(json.dumps(result.summary, indent=2, default=float))
    files[3].write_text(json.dumps(result.timing, indent=2))
    if plots and not result.steps.empty:
        files += plot_episode(result, out_dir / "plots", arm)
    return files
