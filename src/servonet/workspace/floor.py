"""The lowest height the TCP may reach: the table plane plus a clearance, and the arrival floor.

One source for both the static checks and the safety supervisor: the table
plane and clearance live in :class:`~servonet.workspace.config.WorkspaceConfig`;
the supervisor's z floor is :func:`episode_floor` (the higher of z_a minus its
margin and the table floor), so ``control.arrival_z_mm=-50`` cannot send the TCP
into the table, and :func:`check_arrival_height` refuses such a z_a before
anything moves.
"""

from __future__ import annotations

from dataclasses import dataclass

from servonet.errors import ReachabilityError
from servonet.workspace.config import WorkspaceConfig

__all__ = ["Floor", "check_arrival_height", "episode_floor", "table_floor"]


@dataclass(frozen=True)
class Floor:
    """A lowest TCP height and where it comes from.

    Attributes:
        z_mm: the TCP may not go below this, mm.
        why: the settings it comes from, for messages.
    """

    z_mm: float
    why: str


def table_floor(cfg: WorkspaceConfig) -> Floor:
    """The table plane plus the clearance (``workspace.table``)."""
    t = cfg.table
    return Floor(
        t.z_mm + t.clearance_mm,
        f"table plane workspace.table.z_mm={t.z_mm:g} + workspace.table.clearance_mm={t.clearance_mm:g}",
    )


def episode_floor(arrival_z_mm: float, z_floor_margin_mm: float, cfg: WorkspaceConfig) -> Floor:
    """The servo loop's floor: the higher of ``z_a - margin`` and the table floor.

    Args:
        arrival_z_mm: z_a, mm.
        z_floor_margin_mm: how far below z_a the loop may go, mm (``control.safety.z_floor_margin_mm``).
        cfg: the workspace (table plane and clearance).
    """
    table = table_floor(cfg)
    below_arrival = arrival_z_mm - z_floor_margin_mm
    if below_arrival >= table.z_mm:
        return Floor(
            below_arrival,
            f"control.arrival_z_mm={arrival_z_mm:g} - control.safety.z_floor_margin_mm={z_floor_margin_mm:g}",
        )
    return table


def check_arrival_height(arrival_z_mm: float, cfg: WorkspaceConfig, key: str = "control.arrival_z_mm") -> None:
    """Refuses an arrival height below the table floor.

    Raises:
        ReachabilityError: naming the key, its value and the floor.
    """
    floor = table_floor(cfg)
    if arrival_z_mm < floor.z_mm:
        raise ReachabilityError(
            f"{key}={arrival_z_mm:g} mm is below the table floor z = {floor.z_mm:g} mm ({floor.why}): "
            f"the TCP would go into the table; set {key} >= {floor.z_mm:g}",
            point=key,
        )
