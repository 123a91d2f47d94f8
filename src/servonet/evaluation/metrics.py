"""Closed-loop metrics: one flat row per episode, aggregates per group.

:func:`episode_metrics` reads an episode of :func:`servonet.control.run_episode`
(its summary — final error, path length, joint-speed ratio, manipulability,
safety events per rule — and its per-step table for the TCP travel) and adds
the success decision. :func:`aggregate` turns many rows into the numbers of
``report.json`` (success rate; final error median / p95 / max; time to
target; path length; max joint-speed ratio; min manipulability; safety events).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from servonet.control import EpisodeResult

__all__ = ["episode_metrics", "aggregate", "error_stats"]

_NAN = float("nan")


def _num(v: float | None) -> float:
    return _NAN if v is None else float(v)


def episode_metrics(
    result: EpisodeResult, blank_max_travel_mm: float, handover_z_mm: float = 40.0
) -> dict[str, float | int | bool | str]:
    """Flat metrics of one episode.

    A die episode succeeds when it ``reached`` the die: the episode's own
    success rule (stopped at z_a with the final TCP–die xy distance at most
    ``ControlConfig.success_threshold_mm``, :func:`servonet.control.summary.summarize`);
    a blank-table episode (no die at the end) succeeds when the TCP never got
    farther than ``blank_max_travel_mm`` from its start.

    Args:
        result: the episode (``summary`` and ``steps`` of ``run_episode``).
        blank_max_travel_mm: blank table: largest TCP travel, mm.
        handover_z_mm: height h of the coarse -> refine hand-over, mm.

    Returns:
        ``success``, ``reached``, ``stop_reason``, ``final_error_mm`` (NaN
        without die), ``final_yaw_error_deg`` (fingers vs the die's faces mod 90°, NaN
        without die), ``final_dx_mm``, ``final_dy_mm`` (TCP − die),
        ``final_x_mm``, ``final_y_mm``, ``final_z_mm``, ``die_final_x_mm``,
        ``die_final_y_mm`` (where the die ended, NaN without), ``time_to_target_s``
        (NaN unless reached), ``duration_s``, ``steps``, ``path_length_mm``,
        ``max_travel_mm``, ``max_joint_speed_ratio``, ``min_manipulability``,
        ``max_kappa``, ``safety_events`` (ticks summed over rules),
        ``safety_codes`` (``RULE:ticks;...``), ``admittance_steps``, ``rise_steps`` (after a push), ``refine_steps``.
    """
    s = result.summary
    steps = result.steps
    tcp = np.full((1, 3), np.nan) if steps.empty else steps[["tcp_x_mm", "tcp_y_mm", "tcp_z_mm"]].to_numpy(dtype=float)
    final = tcp[-1]
    travel = float(np.nanmax(np.linalg.norm(tcp - tcp[0], axis=1))) if not steps.empty else _NAN
    target = s.get("target_xy_mm")
    reached = s.get("stop_reason") == "reached"
    if target is None:
        dx = dy = err = _NAN
        success = bool(travel <= blank_max_travel_mm)
    else:
        dx, dy = (final[:2] - np.asarray(target, dtype=float)).tolist()
        err = _num(s.get("final_error_mm"))
        success = reached
    below = np.flatnonzero(tcp[:, 2] <= handover_z_mm)
    handover = (
        _NAN if target is None or below.size == 0 else float(np.hypot(*(tcp[below[0], :2] - np.asarray(target, float))))
    )
    events = s.get("safety_events") or {}
    return {
        "success": success,
        "reached": reached,
        "stop_reason": str(s.get("stop_reason", "")),
        "final_error_mm": err,
        "final_yaw_error_deg": _NAN if target is None else _num(s.get("final_yaw_error_deg")),
        "final_dx_mm": dx,
        "final_dy_mm": dy,
        "handover_error_mm": handover,
        "final_x_mm": float(final[0]),
        "final_y_mm": float(final[1]),
        "final_z_mm": float(final[2]),
        "die_final_x_mm": _NAN if target is None else float(target[0]),
        "die_final_y_mm": _NAN if target is None else float(target[1]),
        "time_to_target_s": _num(s.get("time_to_target_s")),
        "duration_s": _num(s.get("duration_s")),
        "steps": int(s.get("steps", 0)),
        "path_length_mm": _num(s.get("path_length_mm")),
        "max_travel_mm": travel,
        "max_joint_speed_ratio": _num(s.get("max_joint_speed_ratio")),
        "min_manipulability": _num(s.get("min_manipulability")),
        "max_kappa": _num(s.get("max_kappa")),
        "safety_events": int(sum(events.values())),
        "safety_codes": ";".join(f"{k}:{v}" for k, v in sorted(events.items())),
        "admittance_steps": int(s.get("admittance_steps", 0)),
        "rise_steps": int(s.get("rise_steps", 0)),
        "refine_steps": int((s.get("network_steps") or {}).get("refine", 0)),
    }


def error_stats(errors_mm: ArrayLike) -> dict[str, float]:
    """Median, p95 and max of the finite final errors (NaN when there are none), in their unit (mm, deg)."""
    e = np.asarray(errors_mm, dtype=float)
    e = e[np.isfinite(e)]
    if e.size == 0:
        return {"median": _NAN, "p95": _NAN, "max": _NAN}
    return {"median": float(np.median(e)), "p95": float(np.percentile(e, 95)), "max": float(e.max())}


def _finite(x: pd.Series) -> np.ndarray:
    a = x.to_numpy(dtype=float)
    return a[np.isfinite(a)]


def aggregate(rows: pd.DataFrame) -> dict[str, object]:
    """Aggregate numbers of a set of episodes (rows of :func:`episode_metrics`).

    Returns:
        ``episodes``, ``success_rate``, ``reached_rate``, ``final_error_mm``
        ``{median, p95, max}`` (over episodes with a die), ``final_yaw_error_deg``
        ``{median, p95, max}`` (the same episodes; NaN where no yaw was measured), ``handover_error_mm``
        ``{median, p95, max}``, ``time_to_target_s``
        ``{median, max}``, ``path_length_mm_median``, ``max_joint_speed_ratio``
        (max), ``min_manipulability`` (min), ``safety_events`` (sum).
    """
    if len(rows) == 0:
        raise ValueError("no episodes to aggregate")
    ttt, path, ratio, manip = (
        _finite(rows[c]) for c in ("time_to_target_s", "path_length_mm", "max_joint_speed_ratio", "min_manipulability")
    )
    return {
        "episodes": len(rows),
        "success_rate": float(rows["success"].astype(float).mean()),
        "reached_rate": float(rows["reached"].astype(float).mean()),
        "final_error_mm": error_stats(rows["final_error_mm"]),
        "final_yaw_error_deg": error_stats(rows.get("final_yaw_error_deg", [])),
        "handover_error_mm": error_stats(rows["handover_error_mm"]),
        "time_to_target_s": {
            "median": float(np.median(ttt)) if ttt.size else _NAN,
            "max": float(ttt.max()) if ttt.size else _NAN,
        },
        "path_length_mm_median": float(np.median(path)) if path.size else _NAN,
        "max_joint_speed_ratio": float(ratio.max()) if ratio.size else _NAN,
        "min_manipulability": float(manip.min()) if manip.size else _NAN,
        "safety_events": int(rows["safety_events"].sum()),
    }
