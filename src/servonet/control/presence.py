"""No target, no motion, with hysteresis: the presence gate as a latch (issue 11).

The thesis gate (ch. 7) holds the arm still while the norm of the network's raw linear
output is under a threshold (unitless: labels are unit vectors, blank-frame labels 0;
each exported policy measures its own on its training data, :mod:`servonet.deploy.presence`).
Under a varied world the norm of a die in view can sag mid-approach under the threshold
that was measured on the training frames (a wood-grain table under a low camera gain: 0.50-0.55
against a 0.581 gate), and the arm is then held until the time limit with the die in view.

The latch keeps the start rule and relaxes only the continuation: motion starts when the norm
reaches the threshold; once started, it continues while the norm stays at least
``release_fraction`` x the threshold, and never below a role's floor (an exported policy's
``blank_max``: the largest norm it gave on a blank table of its training data, so a frame that
looks blank to it still holds the arm); under that, the arm is held and the full threshold is
needed again. ``release_fraction = 1`` is the plain gate. A blank table is held as before: its
norm must reach the full threshold to start. State is per network role and cleared by
:meth:`PresenceLatch.reset` (every episode).
"""

from __future__ import annotations

from collections.abc import Mapping

from servonet.errors import ConfigError

__all__ = ["PresenceLatch"]


class PresenceLatch:
    """The presence gate with a lower release threshold once motion has started.

    Args:
        thresholds: role -> the start threshold on ``||raw linear output||`` (unitless, >= 0;
            0 disables the gate for that role).
        release_fraction: continuing needs ``release_fraction`` x the role's threshold, in (0, 1]
            (no default here: ``control.presence_release_fraction`` is its one home).
        floors: role -> the norm the release never goes under (unitless, >= 0; a role left
            out: 0); above its threshold, the threshold (the plain gate).

    Raises:
        ConfigError: ``release_fraction`` outside (0, 1], a negative threshold or floor.
    """

    def __init__(
        self,
        thresholds: Mapping[str, float],
        release_fraction: float,
        floors: Mapping[str, float] | None = None,
    ):
        if not 0.0 < release_fraction <= 1.0:
            raise ConfigError(f"presence release_fraction={release_fraction} must be in (0, 1]")
        if any(t < 0 for t in thresholds.values()):
            raise ConfigError(f"presence thresholds must be >= 0, got {dict(thresholds)}")
        floors = dict(floors or {})
        if any(not f >= 0 for f in floors.values()):  # NaN refused too
            raise ConfigError(f"presence release floors must be >= 0, got {floors}")
        self.thresholds = dict(thresholds)
        self.release_fraction = float(release_fraction)
        self.floors = {role: float(floors.get(role, 0.0)) for role in self.thresholds}
        self._moving: dict[str, bool] = {}
        self.reset()

    def reset(self) -> None:
        """Forgets every role's state: the next tick needs the full threshold."""
        self._moving = {role: False for role in self.thresholds}

    def release_threshold(self, role: str) -> float:
        """The norm under which a moving ``role`` is held (unitless): the fraction, floored, at most the gate."""
        gate = self.thresholds[role]
        return min(gate, max(gate * self.release_fraction, self.floors[role]))

    def allows(self, role: str, norm: float) -> bool:
        """Whether ``role``'s output of raw linear norm ``norm`` may move the arm this tick.

        Args:
            role: the network that runs (a key of ``thresholds``).
            norm: ``||raw linear output||`` of this tick's frame (unitless; NaN holds the arm).

        Returns:
            True: drive by the output; False: zero twist. Updates the role's state.
        """
        need = self.release_threshold(role) if self._moving[role] else self.thresholds[role]
        self._moving[role] = bool(norm >= need)  # NaN compares False: held, and re-armed
        return self._moving[role]
